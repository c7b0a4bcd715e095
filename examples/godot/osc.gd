# OSC 1.0 packet parser for VMC (Godot 3.2+, GDScript).
#
# parse(packet) returns an Array of [address: String, args: Array], with
# bundles (nested too) flattened in order. Type tags i, f, s, b, T, F, N, I
# are read; a message with any other tag is dropped whole, as the VMC spec
# asks for arguments of the wrong type (uOSC instead misreads the rest).
# Numbers are big-endian; strings are NUL-terminated and padded to 4 bytes.
extends Reference


func parse(packet: PoolByteArray) -> Array:
	var out := []
	var buf := StreamPeerBuffer.new()
	buf.big_endian = true
	buf.data_array = packet
	_element(buf, packet, 0, packet.size(), out)
	return out


func _element(buf: StreamPeerBuffer, data: PoolByteArray, start: int, end: int, out: Array) -> void:
	if end - start >= 16 and _string(data, start, end)[0] == "#bundle":
		var pos := start + 16  # "#bundle\0" and the 8-byte timetag (VMC sends Immediate)
		while pos + 4 <= end:
			buf.seek(pos)
			var size: int = buf.get_32()
			pos += 4
			if size <= 0 or size % 4 != 0 or pos + size > end:
				return  # malformed: stop reading this bundle
			_element(buf, data, pos, pos + size, out)
			pos += size
	elif end > start and data[start] == 47:  # "/": a message
		var message = _message(buf, data, start, end)
		if message != null:
			out.append(message)


# [text, next position] of the OSC string at pos, or ["", -1] when unterminated.
func _string(data: PoolByteArray, pos: int, end: int) -> Array:
	var stop := pos
	while stop < end and data[stop] != 0:
		stop += 1
	if stop >= end:
		return ["", -1]
	var text := "" if stop == pos else data.subarray(pos, stop - 1).get_string_from_utf8()
	return [text, pos + ((stop - pos) / 4 + 1) * 4]


func _message(buf: StreamPeerBuffer, data: PoolByteArray, start: int, end: int):
	var address = _string(data, start, end)
	if address[1] < 0:
		return null
	var tags = _string(data, address[1], end)
	if tags[1] < 0 or not tags[0].begins_with(","):
		return [address[0], []]  # no type tag string: OSC 1.0 treats it as no arguments
	var pos: int = tags[1]
	var args := []
	for tag in tags[0].substr(1, tags[0].length() - 1):
		if tag == "f" or tag == "i":
			if pos + 4 > end:
				return null
			buf.seek(pos)
			args.append(buf.get_float() if tag == "f" else buf.get_32())
			pos += 4
		elif tag == "s":
			var s = _string(data, pos, end)
			if s[1] < 0:
				return null
			args.append(s[0])
			pos = s[1]
		elif tag == "b":
			if pos + 4 > end:
				return null
			buf.seek(pos)
			var n: int = buf.get_32()
			if n < 0 or pos + 4 + n > end:
				return null
			args.append(data.subarray(pos + 4, pos + 3 + n) if n > 0 else PoolByteArray())
			pos += 4 + ((n + 3) / 4) * 4
		elif tag == "T":
			args.append(true)
		elif tag == "F":
			args.append(false)
		elif tag == "N" or tag == "I":
			args.append(null)
		else:
			return null  # a type this parser does not know: drop the message
	return [address[0], args]
