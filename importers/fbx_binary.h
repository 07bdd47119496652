// File: importers/fbx_binary.h
//
// Binary FBX 7.x as Blender, Maya, MotionBuilder and Unreal write and read it, from what
// assimp 5.2.5's binary FBX writer produces (issue 19). That writer gets the types, the values
// and the node tree right but leaves out every nested-block sentinel (the all-zero node record
// that closes a node's list of children: it writes its NULL_RECORD constant as an empty string),
// so its end offsets point past where readers look for one: assimp's own reader refuses the
// file ("FBX-Tokenize ... block offset is out of range") and so does Blender ("failed to read
// nested block sentinel"). CompleteAssimpBinaryFbx reads the node records (each with its end
// offset, property count and property bytes; the properties are copied byte for byte, so every
// type code and array, compressed or not, stays as assimp wrote it) and writes them again with
// the sentinels, the end offsets that follow from them and the footer of FBX 7.x.
//
// The format (publicly documented; checked against Blender 3.4's own exporter and reader): the
// 27-byte header "Kaydara FBX Binary  \0\x1a\0" + uint32 version; node records of end offset,
// property count, property bytes (uint64 each from version 7500, uint32 before), a name length
// byte and the name, the properties, then the children and one all-zero record (25 bytes from
// 7500, 13 before) when the node has children, no properties, or is an object (a child of the
// top-level "Objects": readers expect each object's scope, empty or not, as ASCII FBX's "{ }");
// an all-zero record after the top-level nodes; then the footer: a 16-byte id, zero padding to a
// multiple of 16 bytes (16 when aligned), the version, 120 zero bytes and a 16-byte magic.
//
// Why by hand: no Debian package writes binary FBX but assimp (whose writer is the broken one)
// and Blender (an application, not a library; mocapdb must not need it at run time); Autodesk's
// FBX SDK is proprietary and not packaged. Stateless, thread-safe.
#ifndef MOCAPDB_IMPORTERS_FBX_BINARY_H_
#define MOCAPDB_IMPORTERS_FBX_BINARY_H_

#include <string>
#include <string_view>

#include "model/status.h"

namespace mocapdb {

// The binary FBX `assimp_fbx` (what assimp's "fbx" exporter wrote) with every nested-block
// sentinel, end offset and the footer as the header comment says; when frame_rate_hz > 0, its
// GlobalSettings say that rate (TimeMode the standard mode of 24, 25, 30, 48, 50, 60, 72, 96,
// 100, 120 or 1000 Hz, else custom with CustomFrameRate), since assimp always writes 24 Hz and
// clients (Blender) place the keys on frames of the file's rate. A file that already has its
// sentinels comes back with the same node tree. Errors: Internal "assimp's binary FBX: <what> at
// byte N" when the bytes are not binary FBX node records (no header, a record cut short, an end
// offset outside its parent or before its properties, nesting deeper than 64), or the rate's
// properties are not of the types FBX gives them. Cost: O(size) time, a copy of the bytes.
Result<std::string> CompleteAssimpBinaryFbx(std::string_view assimp_fbx, double frame_rate_hz = 0);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_FBX_BINARY_H_
