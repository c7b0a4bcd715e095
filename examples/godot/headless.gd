# Headless run of the VMC receiver: logs the arm directions after every bundle.
#
#   godot3-server --path examples/godot -s res://headless.gd -- --port 39539 [--frames N] [--timeout S]
#
# Prints "READY <port>" once listening, then per bundle carrying /VMC/Ext/T
# one line "FRAME <T> <bone> <x> <y> <z> ..." (the four arm segments'
# directions in Unity coordinates), and "DONE <bundles>" when N bundles have
# come, or S seconds passed (default 60), or 2 s went by without a bundle
# after the first.
extends SceneTree

const Receiver = preload("res://vmc_receiver.gd")

var receiver
var frames := 0
var expected := -1
var timeout := 60.0
var elapsed := 0.0
var quiet := 0.0


func _init() -> void:
	var port := 39539
	var args := OS.get_cmdline_args()
	for i in range(args.size() - 1):
		if args[i] == "--port":
			port = int(args[i + 1])
		elif args[i] == "--frames":
			expected = int(args[i + 1])
		elif args[i] == "--timeout":
			timeout = float(args[i + 1])
	receiver = Receiver.new()
	receiver.port = port
	receiver.connect("frame_received", self, "_on_frame")
	get_root().add_child(receiver)
	print("READY %d" % port)


func _on_frame(t: float, directions: Dictionary) -> void:
	frames += 1
	quiet = 0.0
	var line := "FRAME %.6f" % t
	for name in directions:
		var d: Vector3 = directions[name]
		line += " %s %.7f %.7f %.7f" % [name, d.x, d.y, d.z]
	print(line)


func _idle(delta: float) -> bool:
	receiver.poll()
	elapsed += delta
	if frames > 0:
		quiet += delta
	if (expected > 0 and frames >= expected) or elapsed > timeout or quiet > 2.0:
		print("DONE %d" % frames)
		quit()
	return false
