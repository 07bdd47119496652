// Scene formats from their first bytes: see scene_format.h.
#include "importers/internal/scene_format.h"

namespace mocapdb::internal {

std::string_view SceneFormatOf(std::string_view bytes) {
  constexpr std::string_view kFbxBinary("Kaydara FBX Binary  \0", 21);
  if (bytes.substr(0, kFbxBinary.size()) == kFbxBinary) return "fbx";
  if (bytes.size() >= 8 && bytes.substr(0, 4) == "glTF" && bytes[4] == 2 && bytes[5] == 0 &&
      bytes[6] == 0 && bytes[7] == 0) {
    return "gltf";
  }
  std::string_view head = bytes.substr(0, 4096);
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  const size_t first = head.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return "";
  const std::string_view text = head.substr(first);
  if (text.substr(0, 5) == "; FBX" || text.find("FBXHeaderExtension:") != std::string_view::npos) {
    return "fbx";
  }
  if (text.front() == '{' && text.find("\"asset\"") != std::string_view::npos) return "gltf";
  if (text.front() == '<' && text.find("<COLLADA") != std::string_view::npos) return "collada";
  return "";
}

}  // namespace mocapdb::internal
