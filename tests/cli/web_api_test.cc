// Tests of the browser view's JSON API (cli/web_api.h) without sockets, on the demo archive of
// tests/testing/demo_archive.h: every endpoint's answer against what the search session and the
// engine compute directly (ranks, scores, paths, local matrices, positions), uploads (parsed by
// the importers, size-limited, evicted), the read-only refusal and --write import, and the
// status and message of each kind of bad request.
#include "cli/web_api.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <httplib.h>

#include <cmath>

#include "cli/demo_motions.h"
#include "cli/web_labels_api.h"
#include "cli/web_server.h"
#include "engine/local_matrix.h"
#include "engine/scorer.h"
#include "importers/bvh_writer.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace mocapdb {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

class WebApiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    demo_ = new std::vector<cli::DemoMotion>(cli::MakeDemoMotions(1, 2));
  }
  static void TearDownTestSuite() {
    delete demo_;
    demo_ = nullptr;
  }
  void SetUp() override {
    path_ = dir_ / "demo.mocapdb";
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, *demo_, false, &archive_));
  }
  std::unique_ptr<cli::WebApi> Api(cli::WebApiOptions options = {}) {
    Result<std::unique_ptr<cli::WebApi>> api = cli::WebApi::Open(path_, options);
    EXPECT_TRUE(api.ok()) << api.status().ToString();
    return api.ok() ? std::move(api).value() : nullptr;
  }
  Result<search::SearchSession> Session() { return testing::OpenReadOnlySession(path_); }
  int64_t Id(const std::string& name) const { return archive_.ids.at(name); }
  std::string Bvh(const std::string& name) const {
    for (const cli::DemoMotion& d : *demo_) {
      if (d.motion.name == name) return WriteBvh(d.motion, 0, d.motion.frame_count - 1);
    }
    ADD_FAILURE() << name;
    return "";
  }

  static std::vector<cli::DemoMotion>* demo_;
  mocapdb::testing::TempDir dir_;
  std::filesystem::path path_;
  std::filesystem::path web_ = dir_ / "web";  // an empty front end for the HTTP tests
  testing::DemoArchive archive_;
};
std::vector<cli::DemoMotion>* WebApiTest::demo_ = nullptr;

TEST_F(WebApiTest, ArchiveListsLabelValuesAndState) {
  auto api = Api();
  const cli::ApiResponse r = api->Archive();
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["motions"], demo_->size());
  EXPECT_EQ(r.body["read_only"], true);
  EXPECT_EQ(r.body["ready"], true);
  EXPECT_EQ(r.body["labels"]["content"], json({"punch", "squat", "walk", "wave"}));
  EXPECT_EQ(r.body["labels"]["style"], json({"big", "fast", "noisy", "normal"}));
  EXPECT_EQ(r.body["configuration"]["id"], archive_.config.stored.id);
}

TEST_F(WebApiTest, MotionsFilterAndPage) {
  auto api = Api();
  cli::ApiResponse r = api->Motions("content = 'walk'", 0, 0);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["count"], 8);  // 4 styles x 2 takes
  for (const json& m : r.body["motions"]) EXPECT_EQ(m["labels"]["content"], "walk");
  r = api->Motions("content = 'walk'", 3, 6);
  EXPECT_EQ(r.body["count"], 8);
  EXPECT_EQ(r.body["motions"].size(), 2u);  // rows 6 and 7 only
  r = api->Motions("", 0, 0);
  EXPECT_EQ(r.body["motions"].size(), demo_->size());
  r = api->Motions("no_such_column = 1", 0, 0);
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("--where"));
  EXPECT_EQ(api->Motions("", 0, -1).status, 400);
  EXPECT_EQ(api->Motion(Id("demo_walk_fast_001")).body["name"], "demo_walk_fast_001");
  r = api->Motion(9999);
  EXPECT_EQ(r.status, 404);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("motion 9999"));
}

TEST_F(WebApiTest, PosesAreTheStoredPositions) {
  auto api = Api();
  const int64_t id = Id("demo_wave_big_002");
  const cli::ApiResponse r = api->StoredPoses(id);
  ASSERT_EQ(r.status, 200);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Session());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, session.archive().Load(id));
  EXPECT_EQ(r.body["frames"], motion.frame_count);
  EXPECT_EQ(r.body["up"], "y");
  ASSERT_EQ(r.body["joints"].size(), static_cast<size_t>(motion.joint_count()));
  for (int j = 0; j < motion.joint_count(); ++j) {
    EXPECT_EQ(r.body["joints"][j]["name"], motion.skeleton.joints[j].name);
    EXPECT_EQ(r.body["joints"][j]["parent"], motion.skeleton.joints[j].parent);
  }
  const json& p = r.body["positions"];
  ASSERT_EQ(p.size(), static_cast<size_t>(motion.positions.size()));
  for (size_t c = 0; c < p.size(); c += 37) {
    EXPECT_NEAR(p[c].get<double>(), motion.positions.data()[c], 1e-4) << c;
  }
}

TEST_F(WebApiTest, QueryEqualsTheSessionWithPaths) {
  auto api = Api();
  const int64_t id = Id("demo_walk_normal_001");
  cli::ApiResponse r =
      api->Query(json({{"query", {{"id", id}}}, {"measure", "dtw"}, {"k", 5}}).dump());
  ASSERT_EQ(r.status, 200) << r.body.dump();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Session());
  search::QueryOptions q;
  q.measure = engine::Measure::kDtw;
  q.k = 5;
  q.want_path = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult expected, session.QueryStored(id, -1, -1, q));
  ASSERT_EQ(r.body["results"].size(), expected.hits.size());
  for (size_t i = 0; i < expected.hits.size(); ++i) {
    const json& hit = r.body["results"][i];
    EXPECT_EQ(hit["rank"], i + 1);
    EXPECT_EQ(hit["motion_id"], expected.hits[i].motion_id);
    EXPECT_DOUBLE_EQ(hit["score"].get<double>(), expected.hits[i].score.score);
    ASSERT_EQ(hit["path"].size(), expected.hits[i].score.path.size());
    EXPECT_EQ(hit["path"].front(), json({0, expected.hits[i].score.path.front().second}));
  }
  EXPECT_EQ(r.body["results"][0]["labels"]["content"], "walk");
  EXPECT_EQ(r.body["query"]["motion_id"], id);
  // A cut stored query, partial: frames in the clip's numbering, a segment per result.
  r = api->Query(json({{"query", {{"id", Id("demo_wave_big_001")}}},
                       {"frames", "20:49"},
                       {"partial", true},
                       {"k", 3}})
                     .dump());
  ASSERT_EQ(r.status, 200) << r.body.dump();
  for (const json& hit : r.body["results"]) {
    EXPECT_LE(hit["start_frame"].get<int>(), hit["end_frame"].get<int>());
    EXPECT_EQ(hit["path"].front()[0], 20);
  }
  EXPECT_EQ(r.body["query"]["first_frame"], 20);
  EXPECT_EQ(r.body["query"]["frames"], 30);
}

TEST_F(WebApiTest, CompareGivesScorePathAndMatrix) {
  auto api = Api();
  const int64_t a = Id("demo_squat_normal_001"), b = Id("demo_squat_fast_002");
  for (const char* measure : {"altk", "dtw", "amss"}) {
    SCOPED_TRACE(measure);
    const cli::ApiResponse r = api->Compare(json({{"query", {{"id", a}}},
                                                  {"match", {{"id", b}}},
                                                  {"measure", measure},
                                                  {"max_cells", 16}})
                                                .dump());
    ASSERT_EQ(r.status, 200) << r.body.dump();
    MOCAPDB_ASSERT_OK_AND_ASSIGN(engine::Measure m, engine::ParseMeasure(measure));
    const engine::FeatureSequence& qa = engine::SequenceFor(archive_.prepared.at(a), m);
    const engine::FeatureSequence& qb = engine::SequenceFor(archive_.prepared.at(b), m);
    engine::ScoreOptions options;
    options.want_path = true;
    const engine::MatchScore expected = engine::ScoreSequences(m, qa, qb, options);
    EXPECT_DOUBLE_EQ(r.body["score"].get<double>(), expected.score);
    ASSERT_EQ(r.body["path"].size(), expected.path.size());
    EXPECT_EQ(r.body["path"].back(),
              json({expected.path.back().first, expected.path.back().second}));
    const engine::LocalMatrix matrix = engine::ComputeLocalMatrix(m, qa, qb, 16);
    const json& jm = r.body["matrix"];
    EXPECT_EQ(jm["rows"], matrix.rows);
    EXPECT_EQ(jm["cols"], matrix.cols);
    EXPECT_LE(matrix.rows, 16);
    EXPECT_EQ(jm["row_frames"], json(matrix.row_frames));
    EXPECT_EQ(jm["kind"], std::string(m == engine::Measure::kDtw ? "distance" : "similarity"));
    ASSERT_EQ(jm["values"].size(), matrix.values.size());
    EXPECT_FLOAT_EQ(jm["values"][5].get<float>(), matrix.values[5]);
    EXPECT_EQ(r.body["start_frame"], -1);
  }
  // Partial with a cut query: the segment lies in the match, query frames start at the cut.
  const cli::ApiResponse p = api->Compare(json({{"query", {{"id", Id("demo_wave_big_001")}}},
                                                {"match", {{"id", Id("demo_wave_fast_002")}}},
                                                {"frames", "10:39"},
                                                {"partial", true},
                                                {"measure", "dtw"}})
                                              .dump());
  ASSERT_EQ(p.status, 200) << p.body.dump();
  EXPECT_GE(p.body["start_frame"].get<int>(), 0);
  EXPECT_EQ(p.body["path"].front()[0], 10);
  EXPECT_EQ(p.body["matrix"]["row_frames"].front(), 10);
  EXPECT_EQ(p.body["matrix"]["first_query_frame"], 10);
}

TEST_F(WebApiTest, UploadsAreParsedLimitedAndUsable) {
  cli::WebApiOptions options;
  options.max_upload_bytes = 400000;
  options.max_uploads = 2;
  auto api = Api(options);
  const std::string bvh = Bvh("demo_punch_big_001");
  cli::ApiResponse r = api->Upload(bvh, "../../etc/clip.bvh");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  const std::string u = r.body["upload"];
  EXPECT_EQ(r.body["name"], "clip");  // the path part of the name is dropped
  EXPECT_EQ(r.body["frames"], archive_.prepared.at(Id("demo_punch_big_001")).poses.source_frames);
  // As a DTW query it finds the stored copy of itself first (A-LTK's mean similarity per path
  // cell need not peak at the motion itself).
  r = api->Query(json({{"query", {{"upload", u}}}, {"k", 2}, {"measure", "dtw"}}).dump());
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["results"][0]["motion_id"], Id("demo_punch_big_001"));
  EXPECT_EQ(r.body["query"]["upload"], u);
  EXPECT_EQ(api->UploadPoses(u).status, 200);
  EXPECT_EQ(api->Compare(json({{"query", {{"upload", u}}}, {"match", {{"id", 1}}}}).dump()).status,
            200);
  // Bad files: the importer's message names the file and line.
  r = api->Upload(bvh.substr(0, bvh.size() / 2), "half.bvh");
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("half.bvh"));
  r = api->Upload("not a motion", "x.amc");
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(),
              HasSubstr("uploads take one BVH, C3D, TRC, FBX, glTF or Collada file"));
  // A scene upload is parsed in the child process; a .gltf may not name a file on the server.
  r = api->Upload(R"({"asset": {"version": "2.0"}, "buffers": [{"byteLength": 4, "uri": )"
                  R"("../../../../etc/hostname"}]})",
                  "x.gltf");
  EXPECT_EQ(r.status, 400);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("x.gltf: assimp: "));
  r = api->Upload(std::string(400001, 'x'), "big.bvh");
  EXPECT_EQ(r.status, 413);
  // Only the newest max_uploads stay.
  ASSERT_EQ(api->Upload(bvh, "b.bvh").status, 200);
  ASSERT_EQ(api->Upload(bvh, "c.bvh").status, 200);
  r = api->UploadPoses(u);
  EXPECT_EQ(r.status, 404);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("no such upload"));
}

TEST_F(WebApiTest, RealClipPosesDropTheStageRoot) {
  // Bandai Namco's joint_Root stays at the stage origin while the body walks 4 m away: it is
  // sent as a gap and its child (Hips) as a root, so the page draws no bone to the origin.
  const std::string file =
      std::string(MOCAPDB_SHARED_DATA) + "/bandai-namco-1/data/dataset-1_walk_angry_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(file);
  auto api = Api();
  const cli::ApiResponse up = api->Upload(testing::ReadWholeFile(file), "walk.bvh");
  ASSERT_EQ(up.status, 200) << up.body.dump();
  const cli::ApiResponse r = api->UploadPoses(up.body["upload"].get<std::string>());
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body["up"], "y");
  EXPECT_EQ(r.body["stage_root"], true);
  EXPECT_EQ(r.body["joints"][0]["name"], "joint_Root");
  EXPECT_EQ(r.body["joints"][1]["name"], "Hips");
  EXPECT_EQ(r.body["joints"][1]["parent"], -1);
  EXPECT_EQ(r.body["joints"][2]["parent"], 1);
  EXPECT_TRUE(r.body["positions"][0].is_null());
  // Frame 0's Hips: the file's first position channels (7.09291, 90.954, -401.248).
  EXPECT_NEAR(r.body["positions"][3].get<double>(), 7.0929, 1e-3);
  EXPECT_NEAR(r.body["positions"][5].get<double>(), -401.248, 1e-3);
  // The demo rig's root is its moving pelvis: kept.
  const cli::ApiResponse demo = api->StoredPoses(Id("demo_walk_normal_001"));
  EXPECT_EQ(demo.body["stage_root"], false);
  EXPECT_EQ(demo.body["joints"][1]["parent"], 0);
}

TEST_F(WebApiTest, ImportNeedsWriteAndStoresTheUpload) {
  const std::string bvh = Bvh("demo_walk_big_002");
  {
    auto api = Api();
    const std::string u = api->Upload(bvh, "walk.bvh").body["upload"];
    const std::string before = testing::ReadWholeFile(path_);
    const cli::ApiResponse r = api->ImportUpload(u, "{}");
    EXPECT_EQ(r.status, 403);
    EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("--write"));
    EXPECT_EQ(testing::ReadWholeFile(path_), before);
  }
  cli::WebApiOptions writable;
  writable.writable = true;
  auto api = Api(writable);
  const std::string u = api->Upload(bvh, "walk.bvh").body["upload"];
  EXPECT_EQ(api->ImportUpload(u, R"({"labels": {"content": 3}})").status, 400);
  cli::ApiResponse r = api->ImportUpload(u, R"({"labels": {"content": "walk", "style": "new"}})");
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["status"], "inserted");
  const int64_t id = r.body["id"];
  EXPECT_EQ(api->Archive().body["motions"], demo_->size() + 1);
  EXPECT_EQ(api->Motion(id).body["labels"]["style"], "new");
  // The reopened session searches the new motion: its twin comes first (by DTW: an exact copy
  // is at distance 0, while A-LTK's mean similarity per path cell need not peak at a copy).
  r = api->Query(json({{"query", {{"id", id}}}, {"k", 1}, {"measure", "dtw"}}).dump());
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["results"][0]["motion_id"], Id("demo_walk_big_002"));
  EXPECT_EQ(api->ImportUpload(u, "{}").body["status"], "skipped");
}

// POSTs an empty body to `path` on a WebServer over `api` (routing, percent-decoding and the
// role check as in `serve`; an open server's requests have the write role), serving an empty
// front end from `web_dir`.
cli::ApiResponse Post(cli::WebApi& api, const std::string& path,
                      const std::filesystem::path& web_dir) {
  std::filesystem::create_directories(web_dir);
  cli::WebServerOptions options;
  options.port = 0;
  options.web_dir = web_dir;
  Result<std::unique_ptr<cli::WebServer>> server = cli::WebServer::Start(&api, options);
  if (!server.ok()) return {0, json{{"error", server.status().ToString()}}};
  httplib::Client client("127.0.0.1", (*server)->port());
  auto r = client.Post(path, "", "application/json");
  (*server)->Stop();
  if (!r) return {0, json{{"error", "no answer"}}};
  return {r->status, json::parse(r->body, nullptr, false)};
}

// Stores suggestions on the demo archive as `mocapdb suggest --apply` would (keys the demo
// motions lack, so the archive takes them).
void Suggest(const std::filesystem::path& path, const std::vector<LabelSuggestion>& rows) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path, OpenOptions{}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const int64_t stored, archive.PutSuggestedLabels(rows));
  ASSERT_EQ(stored, static_cast<int64_t>(rows.size()));
}

TEST_F(WebApiTest, SuggestedLabelsAreAcceptedOrRejectedOnAWriteServer) {
  const int64_t id = Id("demo_walk_fast_001");
  ASSERT_NO_FATAL_FAILURE(Suggest(path_, {{id, "mood", {"calm", 0.75, "knn altk k=10", ""}},
                                          {id, "camera/angle", {"low", 0.5, "knn altk k=10", ""}},
                                          {id, "tempo", {"brisk", 0.25, "knn altk k=10", ""}}}));
  // The motion before: given labels and the three suggestions apart.
  auto api = Api();
  const json before = api->Motion(id).body;
  ASSERT_EQ(before["suggested_labels"].size(), 3u) << before.dump();
  EXPECT_EQ(before["suggested_labels"]["mood"]["value"], "calm");
  EXPECT_EQ(before["suggested_labels"]["mood"]["confidence"], 0.75);
  EXPECT_EQ(before["labels"].count("mood"), 0u);

  // Read-only server: 403, nothing changed.
  const json listing = api->Motions("", 0, 0).body;
  const std::string accept = "/api/motions/" + std::to_string(id) + "/suggested_labels/";
  int routes = 0;  // both need the write role (a read token gets 403: web_team_test.cc)
  for (const cli::ApiRoute& route : cli::ApiRoutes()) {
    if (route.pattern.find("suggested_labels") == std::string::npos) continue;
    ++routes;
    EXPECT_EQ(route.method, "POST");
    EXPECT_EQ(route.role, cli::Role::kWrite) << route.pattern;
  }
  EXPECT_EQ(routes, 2);
  cli::ApiResponse r = Post(*api, accept + "mood/accept", web_);
  EXPECT_EQ(r.status, 403);
  EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr("--write"));
  r = Post(*api, accept + "mood/reject", web_);
  EXPECT_EQ(r.status, 403);
  EXPECT_EQ(api->Motions("", 0, 0).body, listing);
  api.reset();

  cli::WebApiOptions writable;
  writable.writable = true;
  api = Api(writable);
  // Accept: the value becomes a given label, the suggestion is gone, the others stay.
  r = Post(*api, accept + "mood/accept", web_);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  json expected = before;
  expected["labels"]["mood"] = "calm";
  expected["suggested_labels"].erase("mood");
  EXPECT_EQ(
      r.body,
      json({{"action", "accepted"}, {"key", "mood"}, {"value", "calm"}, {"motion", expected}}));
  EXPECT_EQ(api->Motion(id).body, expected);
  // The read sessions see it: --where on the given label finds the motion.
  r = api->Motions("mood = 'calm'", 0, 0);
  ASSERT_EQ(r.body["count"], 1) << r.body.dump();
  EXPECT_EQ(r.body["motions"][0]["id"], id);

  // Reject, with a key holding a "/" (the HTTP layer hands the decoded path over).
  r = Post(*api, accept + "camera/angle/reject", web_);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  expected["suggested_labels"].erase("camera/angle");
  EXPECT_EQ(r.body, json({{"action", "rejected"},
                          {"key", "camera/angle"},
                          {"value", "low"},
                          {"motion", expected}}));
  EXPECT_EQ(expected["labels"].count("camera/angle"), 0u);
  EXPECT_EQ(api->Motion(id).body, expected);

  // Errors leave the archive as it is.
  const json kept = api->Motions("", 0, 0).body;
  r = Post(*api, "/api/motions/9999/suggested_labels/tempo/accept", web_);
  EXPECT_EQ(r.status, 404);
  EXPECT_EQ(r.body["error"], "motion 9999: no such motion");
  r = Post(*api, accept + "mood/accept", web_);  // accepted already
  EXPECT_EQ(r.status, 404);
  EXPECT_THAT(r.body["error"].get<std::string>(),
              HasSubstr("motion " + std::to_string(id) + " has no suggested label \"mood\""));
  r = Post(*api, accept + "content/reject", web_);  // a given label is no suggestion
  EXPECT_EQ(r.status, 404);
  EXPECT_THAT(r.body["error"].get<std::string>(),
              HasSubstr("motion " + std::to_string(id) + " has no suggested label \"content\""));
  EXPECT_EQ(Post(*api, accept + "tempo/delete", web_).status, 404);  // no such route
  EXPECT_EQ(api->Motions("", 0, 0).body, kept);
  // The last suggestion rejected: the motion's JSON has no suggested_labels at all.
  r = Post(*api, accept + "tempo/reject", web_);
  ASSERT_EQ(r.status, 200) << r.body.dump();
  EXPECT_EQ(r.body["motion"].count("suggested_labels"), 0u) << r.body.dump();
}

TEST_F(WebApiTest, SuggestedLabelKeysArePercentEncodedOverHttp) {
  const int64_t id = Id("demo_squat_big_001");
  ASSERT_NO_FATAL_FAILURE(Suggest(path_, {{id, "camera/angle x", {"low", 0.5, "knn", ""}}}));
  cli::WebApiOptions writable;
  writable.writable = true;
  auto api = Api(writable);
  cli::WebServerOptions options;
  options.port = 0;
  options.web_dir = web_;
  std::filesystem::create_directories(web_);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::unique_ptr<cli::WebServer> server,
                               cli::WebServer::Start(api.get(), options));
  httplib::Client client("127.0.0.1", server->port());
  const std::string base = "/api/motions/" + std::to_string(id) + "/suggested_labels/";
  auto accepted = client.Post(base + "camera%2Fangle%20x/accept", "", "application/json");
  ASSERT_TRUE(accepted);
  ASSERT_EQ(accepted->status, 200) << accepted->body;
  const json body = json::parse(accepted->body);
  EXPECT_EQ(body["key"], "camera/angle x");
  EXPECT_EQ(body["motion"]["labels"]["camera/angle x"], "low");
  auto again = client.Post(base + "camera%2Fangle%20x/reject", "", "application/json");
  ASSERT_TRUE(again);
  EXPECT_EQ(again->status, 404);
  EXPECT_THAT(
      json::parse(again->body)["error"].get<std::string>(),
      HasSubstr("motion " + std::to_string(id) + " has no suggested label \"camera/angle x\""));
  server->Stop();
}

TEST_F(WebApiTest, BadRequestsSayWhatIsWrong) {
  auto api = Api();
  struct Case {
    std::string body;
    int status;
    std::string message;
  };
  const std::vector<Case> cases = {
      {"not json", 400, "not JSON"},
      {"[1]", 400, "not an object"},
      {R"({"k": 5})", 400, "\"query\" must be"},
      {R"({"query": {"id": 1}, "k": 0})", 400, "k must be between 1 and 1000"},
      {R"({"query": {"id": 1}, "k": "5"})", 400, "\"k\" must be an integer"},
      {R"({"query": {"id": 1}, "measure": "euclid"})", 400, "unknown measure"},
      {R"({"query": {"id": 1}, "slide": 20})", 400, "needs \"partial\""},
      {R"({"query": {"id": 9999}})", 404, "motion 9999"},
      {R"({"query": {"upload": "u77"}})", 404, "no such upload"},
      {R"({"query": {"id": 1}, "frames": "5:2"})", 400, "5:2"},
      {R"({"query": {"id": 1}, "where": "content = "})", 400, "--where"},
      {R"({"query": {"id": 1}, "frames": "3:3"})", 400, "1 frame"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.body);
    const cli::ApiResponse r = api->Query(c.body);
    EXPECT_EQ(r.status, c.status) << r.body.dump();
    EXPECT_THAT(r.body["error"].get<std::string>(), HasSubstr(c.message));
  }
  EXPECT_EQ(api->Compare(R"({"query": {"id": 1}})").status, 400);
  EXPECT_EQ(api->Compare(R"({"query": {"id": 1}, "match": {"id": 2}, "max_cells": 0})").status,
            400);
  EXPECT_EQ(api->Compare(R"({"query": {"id": 1}, "match": {"id": 9999}})").status, 404);
}

}  // namespace
}  // namespace mocapdb
