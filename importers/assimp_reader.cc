// Loading a scene through assimp: see assimp_reader.h. The file itself is served from the
// caller's bytes (never re-read from disk); only other files it names (a .gltf's buffers) come
// from the disk, through assimp's default file system.
#include "importers/assimp_reader.h"

#include <assimp/DefaultIOSystem.h>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cctype>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "importers/internal/scene_format.h"
#include "importers/internal/scene_motion.h"

namespace mocapdb {
namespace {

// The scene file from memory under its own name; any other file from disk.
class BytesFirstIOSystem : public Assimp::DefaultIOSystem {
 public:
  BytesFirstIOSystem(std::string_view bytes, std::string name, bool external)
      : bytes_(bytes), name_(std::move(name)), external_(external) {}

  bool Exists(const char* file) const override {
    return name_ == file || (external_ && Assimp::DefaultIOSystem::Exists(file));
  }
  Assimp::IOStream* Open(const char* file, const char* mode) override {
    if (name_ == file) {
      return new Assimp::MemoryIOStream(reinterpret_cast<const uint8_t*>(bytes_.data()),
                                        bytes_.size());
    }
    return external_ ? Assimp::DefaultIOSystem::Open(file, mode) : nullptr;
  }
  void Close(Assimp::IOStream* file) override { delete file; }

 private:
  std::string_view bytes_;
  std::string name_;
  bool external_;
};

// assimp picks its importer by the name's extension, then by content; give it the extension
// of the format the content shows, so a clip named "take.dat" still reaches the right one.
std::string NameForAssimp(std::string_view source_name, std::string_view format) {
  std::string name(source_name);
  const size_t slash = name.rfind('/');
  const size_t dot = name.rfind('.');
  const std::string ext = dot == std::string::npos || (slash != std::string::npos && dot < slash)
                              ? ""
                              : name.substr(dot);
  if (format == "fbx" && ext != ".fbx" && ext != ".FBX") return name + ".fbx";
  if (format == "collada" && ext != ".dae" && ext != ".DAE") return name + ".dae";
  return name;
}

// The format a file name's extension says (any letter case), "" for none: the fallback when the
// content does not tell (a glTF whose "asset" key comes after 4 KB, a damaged file).
std::string_view SceneFormatOfName(std::string_view name) {
  std::string ext(std::filesystem::path(name).extension().string());
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".fbx") return "fbx";
  if (ext == ".gltf" || ext == ".glb") return "gltf";
  if (ext == ".dae") return "collada";
  return "";
}

}  // namespace

Result<std::vector<Motion>> ParseScene(std::string_view bytes, std::string_view source_name,
                                       const SceneParseOptions& options) {
  std::string_view format = internal::SceneFormatOf(bytes);
  if (format.empty()) format = SceneFormatOfName(source_name);
  if (format.empty()) {
    return Status::InvalidArgument(source_name, "not an FBX, glTF or Collada file");
  }
  const std::string name = NameForAssimp(source_name, format);
  Assimp::Importer importer;
  importer.SetIOHandler(
      new BytesFirstIOSystem(bytes, name, options.external_files));  // the importer owns it
  // Mixamo's and Maya's pivot helper nodes ("_$AssimpFbx$_") collapse into their bone.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_CAMERAS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_LIGHTS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_MATERIALS, false);
  importer.SetPropertyBool(AI_CONFIG_IMPORT_FBX_READ_TEXTURES, false);
  // Collada nodes by their names ("Hips"), not their ids ("Armature_Hips").
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);
  const aiScene* scene = importer.ReadFile(name, aiProcess_ValidateDataStructure);
  if (scene == nullptr) {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "cannot read the file";
    return Status::InvalidArgument(source_name, "assimp: " + why);
  }
  return internal::SceneToMotions(*scene, source_name, format, options);
}

}  // namespace mocapdb
