"""The desktop application (Qt): tray, calibration wizard, preview.

Everything here only draws and reacts; tracking, solving and sending run in
:class:`armcap.engine.Engine`'s worker thread.
"""
