# A VMC receiver for Godot 3.2+: applies received /VMC/Ext/Bone/Pos local
# rotations to a humanoid Skeleton built here at T-pose rest.
#
# Coordinates. VMC speaks Unity's frame: left-handed, +X right, +Y up, +Z
# forward, the avatar facing +Z. Godot is right-handed, +Y up, -Z forward.
# Mapping Unity (x, y, z) to Godot (x, y, -z) turns the avatar to face
# Godot's forward (-Z) and keeps its right hand on +X; it is a reflection,
# so a rotation R becomes S R S with S = diag(1, 1, -1): the rotation axis
# (a pseudovector) maps to (-x, -y, z) and the angle is kept, so the
# quaternion (x, y, z, w) becomes (-x, -y, z, w), the same rotation as
# (x, y, -z, -w). GodotXRVmcTracker converts the same way.
#
# The skeleton: Hips, Spine, Chest, UpperChest, then per side Shoulder,
# UpperArm, LowerArm, Hand, with armcap's standard adult offsets
# (protocol/bones.py STANDARD_OFFSETS). Rest rotations are identity (T-pose),
# so a bone's pose is its received local rotation. Bones never received stay
# at rest. Received positions are not applied: the skeleton keeps its own
# proportions, as VMagicMirror does with its model.
extends Spatial

signal frame_received(t, directions)

export var port := 39539
export var bind_address := "127.0.0.1"
export var print_every := 0.0  # seconds between printed arm directions; 0 = never

const OscParser = preload("res://osc.gd")

# name, parent, Unity offset (metres): protocol/bones.py STANDARD_OFFSETS.
const BONES = [
	["Hips", "", Vector3(0.0, 0.95, 0.0)],
	["Spine", "Hips", Vector3(0.0, 0.06, 0.0)],
	["Chest", "Spine", Vector3(0.0, 0.11, 0.0)],
	["UpperChest", "Chest", Vector3(0.0, 0.11, 0.0)],
	["LeftShoulder", "UpperChest", Vector3(-0.03, 0.06, 0.0)],
	["LeftUpperArm", "LeftShoulder", Vector3(-0.095, 0.0, 0.0)],
	["LeftLowerArm", "LeftUpperArm", Vector3(-0.26, 0.0, 0.0)],
	["LeftHand", "LeftLowerArm", Vector3(-0.25, 0.0, 0.0)],
	["RightShoulder", "UpperChest", Vector3(0.03, 0.06, 0.0)],
	["RightUpperArm", "RightShoulder", Vector3(0.095, 0.0, 0.0)],
	["RightLowerArm", "RightUpperArm", Vector3(0.26, 0.0, 0.0)],
	["RightHand", "RightLowerArm", Vector3(0.25, 0.0, 0.0)],
]
# Each arm segment runs from its bone to this child bone.
const SEGMENTS = {
	"LeftUpperArm": "LeftLowerArm", "LeftLowerArm": "LeftHand",
	"RightUpperArm": "RightLowerArm", "RightLowerArm": "RightHand",
}

var skeleton := Skeleton.new()
var udp := PacketPeerUDP.new()
var parser = OscParser.new()
var bundles := 0
var last_time := 0.0
var _since_print := 0.0


static func unity_to_godot_vector(v: Vector3) -> Vector3:
	return Vector3(v.x, v.y, -v.z)


static func godot_to_unity_vector(v: Vector3) -> Vector3:
	return Vector3(v.x, v.y, -v.z)


static func unity_to_godot_quat(x: float, y: float, z: float, w: float) -> Quat:
	return Quat(-x, -y, z, w).normalized()


func _ready() -> void:
	skeleton.name = "Skeleton"
	for bone in BONES:
		var index := skeleton.get_bone_count()
		skeleton.add_bone(bone[0])
		if bone[1] != "":
			skeleton.set_bone_parent(index, skeleton.find_bone(bone[1]))
		skeleton.set_bone_rest(index, Transform(Basis(), unity_to_godot_vector(bone[2])))
	add_child(skeleton)
	var err := udp.listen(port, bind_address)
	if err != OK:
		push_error("VMC receiver: cannot listen on %s:%d (error %d)" % [bind_address, port, err])
		return
	print("VMC receiver listening on %s:%d" % [bind_address, port])


func _process(delta: float) -> void:
	poll()
	if print_every > 0.0 and bundles > 0:
		_since_print += delta
		if _since_print >= print_every:
			_since_print = 0.0
			var d := arm_directions()
			for name in d:
				print("%s T=%.3f points (%+.2f, %+.2f, %+.2f) (Unity frame)" % [name, last_time, d[name].x, d[name].y, d[name].z])


# Read every waiting datagram; apply its bones; emit frame_received per /VMC/Ext/T.
func poll() -> void:
	while udp.get_available_packet_count() > 0:
		var packet := udp.get_packet()
		var t = null
		for message in parser.parse(packet):
			var address: String = message[0]
			var args: Array = message[1]
			if address == "/VMC/Ext/Bone/Pos":
				apply_bone(args)
			elif address == "/VMC/Ext/T" and args.size() >= 1 and typeof(args[0]) == TYPE_REAL:
				t = args[0]
		bundles += 1
		if t != null:
			last_time = t
			emit_signal("frame_received", t, arm_directions())


# Bone/Pos: s name, f px, py, pz, f qx, qy, qz, qw (surplus arguments ignored).
func apply_bone(args: Array) -> void:
	if args.size() < 8 or typeof(args[0]) != TYPE_STRING:
		return
	for k in range(1, 8):
		if typeof(args[k]) != TYPE_REAL:
			return  # wrong type: ignore the message (VMC spec)
	var index := skeleton.find_bone(args[0])
	if index < 0:
		return
	var q := unity_to_godot_quat(args[4], args[5], args[6], args[7])
	skeleton.set_bone_pose(index, Transform(Basis(q), Vector3()))


# Unit direction of each arm segment in the skeleton's (= the torso's) frame, Unity coordinates.
func arm_directions() -> Dictionary:
	var out := {}
	for name in SEGMENTS:
		var a := skeleton.get_bone_global_pose(skeleton.find_bone(name)).origin
		var b := skeleton.get_bone_global_pose(skeleton.find_bone(SEGMENTS[name])).origin
		out[name] = godot_to_unity_vector((b - a).normalized())
	return out
