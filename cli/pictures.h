// File: cli/pictures.h
//
// The pictures of `mocapdb render`, drawn with cairo (Debian's libcairo2) to PNG or SVG: the
// browser view's two views of a match, without a browser.
//  - Key poses: `poses` panels in two rows, the query above and the match below; panel k shows
//    the pair of frames at the k-th of `poses` evenly spaced points of the alignment path, so
//    the poses one above the other are the ones the measure paired. Skeletons are drawn as bones
//    (joint to parent) in a three-quarter view about the up axis, each motion centred on its
//    root, one scale for both rows.
//  - Matrix: the local matrix as a heat map (bright = alike, for similarities and distances
//    alike), the query's frames down, the match's across, the alignment path over it and the
//    matched segment marked for partial matches.
#ifndef MOCAPDB_CLI_PICTURES_H_
#define MOCAPDB_CLI_PICTURES_H_

#include <cairo.h>

#include <filesystem>
#include <string>

#include "cli/pair_comparison.h"
#include "model/motion.h"

namespace mocapdb::cli {

struct PictureInput {
  const Motion* query = nullptr;  // the whole query clip (path frames number its frames)
  const Motion* match = nullptr;
  const PairComparison* pair = nullptr;
  std::string title;  // one line above the pictures
};

struct PictureOptions {
  bool poses = true;   // the key-pose strip
  bool matrix = true;  // the heat map
  int pose_count = 8;  // >= 2
  int width = 1200;    // pixels (SVG: points)
};

// Writes the picture to `out`: PNG or SVG by its extension (InvalidArgument for another).
// IOError naming the file when cairo cannot write it. The pictures are deterministic for equal
// input (a test compares them).
Status WritePicture(const PictureInput& input, const PictureOptions& options,
                    const std::filesystem::path& out);

// A cairo surface for a picture file: SVG when `out` ends in .svg (drawn into the file), else
// an ARGB image for FinishPictureFile to write as PNG. Sizes in pixels (SVG: points).
cairo_surface_t* CreatePictureSurface(const std::filesystem::path& out, double width,
                                      double height);
// Writes the PNG (an SVG is complete once finished) and destroys `surface`. IOError
// "<out>: cannot write: <cairo's reason>" when cairo could not write the file.
Status FinishPictureFile(cairo_surface_t* surface, const std::filesystem::path& out);

// Frees cairo's and fontconfig's process-wide caches (fonts loaded for the pictures' text), so
// that a leak checker sees a clean exit. Call once no picture is being drawn on any thread.
void ReleasePictureCaches();

// The up axis of a motion for display (0 x, 1 y, 2 z): Y for the skeleton formats (BVH and
// ASF/AMC are Y-up by convention); for marker data the axis along which the first complete
// frame's markers spread most (a standing body is taller than it is wide or deep).
int DisplayUpAxis(const Motion& motion);

// True when joint 0 is a stage root, not a body part: a link from it to one of its children
// changes length over the motion (no bone does). The Bandai Namco files' joint_Root stays at the
// stage origin while the Hips, a child with position channels, walk metres away. It is not drawn,
// nor are the links to it.
bool IsStageRoot(const Motion& motion);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_PICTURES_H_
