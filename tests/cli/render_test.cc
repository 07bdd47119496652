// Tests of `mocapdb render` (cli/render_command.cc, cli/pictures.h): PNG and SVG written for
// stored and file queries, the default match being the query's best match, the picture's size
// and content (query-coloured and match-coloured skeleton pixels in the strip rows, the red
// path over the heat map), byte-identical output for equal input, and the errors.
#include <cairo.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/demo_motions.h"
#include "importers/bvh_writer.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/run_command.h"

namespace mocapdb {
namespace {

using ::testing::HasSubstr;

using mocapdb::testing::kMocapdb;

// Counts pixels of a PNG close to a colour inside rows [y0, y1).
struct Png {
  int width = 0, height = 0;
  std::vector<uint32_t> pixels;
  int Count(double r, double g, double b, int y0, int y1) const {
    int n = 0;
    for (int y = std::max(y0, 0); y < std::min(y1, height); ++y) {
      for (int x = 0; x < width; ++x) {
        const uint32_t p = pixels[static_cast<size_t>(y) * width + x];
        const double pr = ((p >> 16) & 255) / 255.0, pg = ((p >> 8) & 255) / 255.0,
                     pb = (p & 255) / 255.0;
        if (std::abs(pr - r) < 0.08 && std::abs(pg - g) < 0.08 && std::abs(pb - b) < 0.08) ++n;
      }
    }
    return n;
  }
};

Png ReadPng(const std::string& path) {
  Png png;
  cairo_surface_t* s = cairo_image_surface_create_from_png(path.c_str());
  if (cairo_surface_status(s) == CAIRO_STATUS_SUCCESS) {
    png.width = cairo_image_surface_get_width(s);
    png.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    for (int y = 0; y < png.height; ++y) {
      const auto* row = reinterpret_cast<const uint32_t*>(data + static_cast<size_t>(y) * stride);
      png.pixels.insert(png.pixels.end(), row, row + png.width);
    }
  }
  cairo_surface_destroy(s);
  return png;
}

class RenderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    demo_ = cli::MakeDemoMotions(1, 2);
    path_ = dir_ / "demo.mocapdb";
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, demo_, false, &archive_));
  }
  testing::CommandResult Render(const std::string& args) {
    return testing::RunCommand(testing::ShellQuote(kMocapdb) + " render " + path_.string() + " " +
                               args);
  }
  std::vector<cli::DemoMotion> demo_;
  mocapdb::testing::TempDir dir_;
  std::filesystem::path path_;
  testing::DemoArchive archive_;
};

TEST_F(RenderTest, PngShowsBothSkeletonsAndThePath) {
  const std::string out = dir_ / "walk.png";
  const testing::CommandResult r = Render("--query demo_walk_normal_001 --width 900 -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Png png = ReadPng(out);
  ASSERT_EQ(png.width, 900);
  // Layout (pictures.cc): title 28, then per row a label, panels of min(1.5 w/8, 260), a label.
  const int panel = static_cast<int>(std::min((900 - 32) / 8.0 * 1.5, 260.0));
  const int query_top = 28 + 18, match_top = query_top + panel + 36;
  const int matrix_top = match_top + panel + 18 + 16;
  EXPECT_GT(png.Count(0.13, 0.40, 0.80, query_top, query_top + panel), 200);  // query blue
  EXPECT_EQ(png.Count(0.13, 0.40, 0.80, match_top, match_top + panel), 0);
  EXPECT_GT(png.Count(0.88, 0.42, 0.08, match_top, match_top + panel), 200);  // match orange
  EXPECT_GT(png.Count(1.0, 0.15, 0.35, matrix_top, png.height), 100);         // the red path
  // The same input draws the same bytes.
  const std::string again = dir_ / "again.png";
  ASSERT_EQ(Render("--query demo_walk_normal_001 --width 900 -o " + again).exit_code, 0);
  EXPECT_EQ(testing::ReadWholeFile(out), testing::ReadWholeFile(again));
  // The default match is the best one: naming it explicitly draws the same picture.
  const testing::CommandResult best =
      testing::RunCommand(testing::ShellQuote(kMocapdb) + " query " + path_.string() + " --id " +
                          std::to_string(archive_.ids.at("demo_walk_normal_001")) + " -k 1 --json");
  ASSERT_EQ(best.exit_code, 0);
  const std::string best_name = nlohmann::json::parse(best.out)["results"][0]["name"];
  const std::string named = dir_ / "named.png";
  ASSERT_EQ(Render("--query demo_walk_normal_001 --match " + best_name + " --width 900 -o " + named)
                .exit_code,
            0);
  EXPECT_EQ(testing::ReadWholeFile(out), testing::ReadWholeFile(named));
}

TEST_F(RenderTest, SvgOfAPartialFileQuery) {
  const Motion& wave = demo_[0].motion;
  const std::string clip = dir_ / "clip.bvh";
  for (const cli::DemoMotion& d : demo_) {
    if (d.motion.name == "demo_wave_big_001") {
      std::ofstream(clip) << WriteBvh(d.motion, 0, d.motion.frame_count - 1);
    }
  }
  (void)wave;
  const std::string out = dir_ / "wave.svg";
  const testing::CommandResult r = Render("--query " + clip +
                                          " --frames 20:49 --partial --measure dtw --match "
                                          "demo_wave_fast_002 --what matrix -o " +
                                          out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string svg = testing::ReadWholeFile(out);
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("</svg>"));
  const std::string poses = dir_ / "poses.svg";
  ASSERT_EQ(Render("--query demo_squat_big_001 --what poses --poses 4 -o " + poses).exit_code, 0);
  EXPECT_LT(testing::ReadWholeFile(poses).size(), svg.size() * 4);
}

TEST_F(RenderTest, ErrorsNameTheProblem) {
  testing::CommandResult r = Render("--query demo_walk_normal_001 -o " + (dir_ / "x.jpg"));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr(".png or .svg"));
  r = Render("--query no_such_motion -o " + (dir_ / "x.png"));
  EXPECT_EQ(r.exit_code, 4);
  EXPECT_THAT(r.err, HasSubstr("no_such_motion"));
  r = Render("--query demo_walk_normal_001 --match 9999 -o " + (dir_ / "x.png"));
  EXPECT_EQ(r.exit_code, 4);
  r = Render("--query demo_walk_normal_001 --frames 7:7 -o " + (dir_ / "x.png"));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("1 frame"));
  r = Render("--query demo_walk_normal_001 -o " + (dir_.path() / "no_dir" / "x.png").string());
  EXPECT_EQ(r.exit_code, 6);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x.png"));
}

}  // namespace
}  // namespace mocapdb
