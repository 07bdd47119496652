// File: tests/testing/multi_animation.h
//
// A real scene file holding several animations (issue 19), made by the tests from a real clip:
// each part of the clip is written by assimp as its own .gltf with its .bin (WriteScene,
// importers/assimp_writer.h), and the documents are merged into one .gltf whose animations are
// the parts' (their accessors, buffer views and buffers appended, channels aimed at the nodes of
// the same name). Nothing of glTF is parsed by mocapdb here; assimp reads the result. Test-only.
#ifndef MOCAPDB_TESTS_TESTING_MULTI_ANIMATION_H_
#define MOCAPDB_TESTS_TESTING_MULTI_ANIMATION_H_

#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "importers/assimp_writer.h"
#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::testing {

// One animation of the file: frames [first, last] of the motion, named `name`.
struct AnimationPart {
  std::string name;
  int first = 0;
  int last = 0;
};

// Writes `path` (a .gltf; its parts' .bin files beside it, named "<stem>.<k>.bin") holding one
// animation per part of `motion`, in order. Errors: WriteScene's, IOError when a file cannot be
// read or written, InvalidArgument when a part's document names a node the first lacks.
inline Status WriteMultiAnimationGltf(const Motion& motion, const std::vector<AnimationPart>& parts,
                                      const std::filesystem::path& path) {
  namespace fs = std::filesystem;
  using json = nlohmann::json;
  json merged;
  std::map<std::string, int> node_index;
  for (size_t k = 0; k < parts.size(); ++k) {
    const fs::path part =
        path.parent_path() / (path.stem().string() + "." + std::to_string(k) + ".gltf");
    MOCAPDB_RETURN_IF_ERROR(WriteScene(motion, parts[k].first, parts[k].last, "gltf", part));
    std::ifstream in(part);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in) return Status::IOError(part.string(), "could not be read");
    json doc = json::parse(text, nullptr, false);
    if (doc.is_discarded() || doc["animations"].size() != 1) {
      return Status::InvalidArgument(part.string(), "expected a glTF document of one animation");
    }
    for (json& buffer : doc["buffers"]) {  // "<stem>.<k>.bin", beside the merged file
      buffer["uri"] = (path.parent_path() / buffer["uri"].get<std::string>()).filename().string();
    }
    json animation = doc["animations"][0];
    animation["name"] = parts[k].name;
    if (k == 0) {
      merged = doc;
      merged["animations"] = json::array({animation});
      for (size_t n = 0; n < doc["nodes"].size(); ++n) {
        node_index[doc["nodes"][n].value("name", "")] = static_cast<int>(n);
      }
      continue;
    }
    const size_t buffers = merged["buffers"].size(), views = merged["bufferViews"].size(),
                 accessors = merged["accessors"].size();
    for (json& buffer : doc["buffers"]) merged["buffers"].push_back(buffer);
    for (json view : doc["bufferViews"]) {
      view["buffer"] = view["buffer"].get<size_t>() + buffers;
      merged["bufferViews"].push_back(view);
    }
    for (json accessor : doc["accessors"]) {
      accessor["bufferView"] = accessor["bufferView"].get<size_t>() + views;
      merged["accessors"].push_back(accessor);
    }
    for (json& sampler : animation["samplers"]) {
      sampler["input"] = sampler["input"].get<size_t>() + accessors;
      sampler["output"] = sampler["output"].get<size_t>() + accessors;
    }
    for (json& channel : animation["channels"]) {
      const std::string name =
          doc["nodes"][channel["target"]["node"].get<size_t>()].value("name", "");
      const auto found = node_index.find(name);
      if (found == node_index.end()) {
        return Status::InvalidArgument(part.string(), "node " + name + " is not in the first part");
      }
      channel["target"]["node"] = found->second;
    }
    merged["animations"].push_back(animation);
  }
  std::ofstream out(path);
  out << merged.dump();
  out.close();
  if (!out) return Status::IOError(path.string(), "could not be written");
  for (size_t k = 0; k < parts.size(); ++k) {  // only the .bin files stay
    fs::remove(path.parent_path() / (path.stem().string() + "." + std::to_string(k) + ".gltf"));
  }
  return Status::Ok();
}

}  // namespace mocapdb::testing

#endif  // MOCAPDB_TESTS_TESTING_MULTI_ANIMATION_H_
