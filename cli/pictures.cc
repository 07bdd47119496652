// The pictures of `mocapdb render`: see pictures.h. Cairo draws the same scene on a PNG image
// surface or an SVG surface; everything is computed in user units of the picture's width.
#include "cli/pictures.h"

#include <cairo-svg.h>
#include <cairo.h>
#include <fontconfig/fontconfig.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <vector>

namespace mocapdb::cli {
namespace {

constexpr double kMargin = 16;
constexpr double kTitleHeight = 28;
constexpr double kLabelHeight = 18;
constexpr double kViewAngle = 0.61;  // 35 degrees: a three-quarter view of a body facing +Z

struct Rgb {
  double r, g, b;
};
constexpr Rgb kQueryColor{0.13, 0.40, 0.80};
constexpr Rgb kMatchColor{0.88, 0.42, 0.08};
constexpr Rgb kInk{0.15, 0.15, 0.18};

// A dark-to-bright ramp (navy, teal, green, yellow) for t in [0, 1].
Rgb Ramp(double t) {
  static constexpr std::array<Rgb, 5> kStops = {Rgb{0.05, 0.03, 0.25}, Rgb{0.17, 0.25, 0.55},
                                                Rgb{0.13, 0.57, 0.55}, Rgb{0.45, 0.80, 0.35},
                                                Rgb{0.99, 0.91, 0.15}};
  t = std::clamp(t, 0.0, 1.0) * (kStops.size() - 1);
  const size_t i = std::min<size_t>(static_cast<size_t>(t), kStops.size() - 2);
  const double f = t - i;
  return {kStops[i].r + f * (kStops[i + 1].r - kStops[i].r),
          kStops[i].g + f * (kStops[i + 1].g - kStops[i].g),
          kStops[i].b + f * (kStops[i + 1].b - kStops[i].b)};
}

void SetColor(cairo_t* cr, Rgb c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r, c.g, c.b, alpha);
}

void Text(cairo_t* cr, double x, double y, double size, const std::string& text,
          bool centred = false) {
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  if (centred) {
    cairo_text_extents_t extents;
    cairo_text_extents(cr, text.c_str(), &extents);
    x -= extents.width / 2 + extents.x_bearing;
  }
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

// A motion's frames projected to the picture plane: (across, up) per joint.
struct Projection {
  int up = 1;
  double scale = 1;     // picture units per motion unit
  double floor = 0;     // lowest up coordinate over the motion
  double height = 1;    // extent along up over the motion
  int first_joint = 0;  // 1 when joint 0 is a stage root (IsStageRoot): not drawn
};

// The median of the body joints' coordinate `axis` in one frame (robust to a far-off joint).
double MedianCoordinate(const Eigen::Ref<const Eigen::RowVectorXf>& row, int joints, int first,
                        int axis) {
  std::vector<double> values;
  for (int j = first; j < joints; ++j) {
    const double v = row(3 * j + axis);
    if (std::isfinite(v)) values.push_back(v);
  }
  if (values.empty()) return 0;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  return values[values.size() / 2];
}

Projection MakeProjection(const Motion& motion, double panel_height) {
  Projection p;
  p.up = DisplayUpAxis(motion);
  p.first_joint = IsStageRoot(motion) ? 1 : 0;
  double lo = 1e300, hi = -1e300;
  const PoseMatrix& pos = motion.positions;
  for (Eigen::Index f = 0; f < pos.rows(); ++f) {
    for (int j = p.first_joint; j < motion.joint_count(); ++j) {
      const double v = pos(f, 3 * j + p.up);
      if (!std::isfinite(v)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  if (hi > lo) {
    p.floor = lo;
    p.height = hi - lo;
  }
  p.scale = panel_height / p.height;
  return p;
}

// Draws frame `frame` of `motion` into the panel whose bottom centre is (cx, bottom).
void DrawPose(cairo_t* cr, const Motion& motion, const Projection& p, int frame, double cx,
              double bottom, Rgb color, double line_width) {
  const int a = (p.up + 1) % 3, b = (p.up + 2) % 3;  // Y up: a = z, b = x
  const Eigen::RowVectorXf row = motion.positions.row(frame);
  const int n = motion.joint_count();
  // Each pose centred on its body, so a walk stays in its panel.
  const double root_a = MedianCoordinate(row, n, p.first_joint, a);
  const double root_b = MedianCoordinate(row, n, p.first_joint, b);
  auto screen = [&](int j, double* x, double* y) {
    const double da = row(3 * j + a) - root_a, db = row(3 * j + b) - root_b;
    *x = cx + p.scale * (db * std::cos(kViewAngle) - da * std::sin(kViewAngle));
    *y = bottom - p.scale * (row(3 * j + p.up) - p.floor);
    return std::isfinite(*x) && std::isfinite(*y);
  };
  // The ground under the body.
  cairo_set_source_rgba(cr, 0.6, 0.6, 0.6, 0.8);
  cairo_set_line_width(cr, 1);
  cairo_move_to(cr, cx - 0.35 * p.scale * p.height, bottom + 0.5);
  cairo_line_to(cr, cx + 0.35 * p.scale * p.height, bottom + 0.5);
  cairo_stroke(cr);
  SetColor(cr, color);
  cairo_set_line_width(cr, line_width);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  for (int j = p.first_joint; j < n; ++j) {
    const int parent = motion.skeleton.joints[j].parent;
    if (parent < p.first_joint) continue;
    double x0, y0, x1, y1;
    if (!screen(parent, &x0, &y0) || !screen(j, &x1, &y1)) continue;
    cairo_move_to(cr, x0, y0);
    cairo_line_to(cr, x1, y1);
  }
  cairo_stroke(cr);
  double hx, hy;
  if (screen(p.first_joint, &hx, &hy)) {
    cairo_arc(cr, hx, hy, line_width * 1.2, 0, 2 * M_PI);
    cairo_fill(cr);
  }
}

double PoseSectionHeight(const PictureOptions& o) {
  const double panel = (o.width - 2 * kMargin) / o.pose_count;
  return 2 * (kLabelHeight + std::min(panel * 1.5, 260.0) + kLabelHeight) + kMargin;
}

// The query's pose strip above the match's: returns the height used.
double DrawPoses(cairo_t* cr, const PictureInput& in, const PictureOptions& o, double top) {
  const auto& path = in.pair->score.path;
  const int n = o.pose_count;
  const double panel_w = (o.width - 2 * kMargin) / n;
  const double panel_h = std::min(panel_w * 1.5, 260.0);
  const double body_h = panel_h * 0.88;
  const Projection pq = MakeProjection(*in.query, body_h);
  const Projection pm = MakeProjection(*in.match, body_h);
  const double line_width = std::clamp(panel_w / 60, 1.5, 4.0);
  double y = top;
  for (int row = 0; row < 2; ++row) {
    const Motion& motion = row == 0 ? *in.query : *in.match;
    SetColor(cr, kInk);
    Text(cr, kMargin, y + 13, 13, (row == 0 ? "query: " : "match: ") + motion.name);
    y += kLabelHeight;
    for (int k = 0; k < n && !path.empty(); ++k) {
      const size_t at = static_cast<size_t>(
          std::llround(static_cast<double>(k) * (path.size() - 1) / std::max(n - 1, 1)));
      const int frame = row == 0 ? path[at].first : path[at].second;
      if (frame < 0 || frame >= motion.frame_count) continue;
      const double cx = kMargin + (k + 0.5) * panel_w;
      DrawPose(cr, motion, row == 0 ? pq : pm, frame, cx, y + panel_h,
               row == 0 ? kQueryColor : kMatchColor, line_width);
      SetColor(cr, kInk, 0.8);
      Text(cr, cx, y + panel_h + 14, 11, "frame " + std::to_string(frame), /*centred=*/true);
    }
    y += panel_h + kLabelHeight;
  }
  return y - top + kMargin;
}

// Position of frame f along an axis whose cells start at `starts` (ascending) and end at `end`:
// cell index plus the fraction into it, centred on the cell for an exact start.
double AxisPosition(const std::vector<int>& starts, int end, int f) {
  auto it = std::upper_bound(starts.begin(), starts.end(), f);
  const int r = std::max(static_cast<int>(it - starts.begin()) - 1, 0);
  const int next =
      r + 1 < static_cast<int>(starts.size()) ? starts[r + 1] : std::max(end, starts[r] + 1);
  const double span = std::max(next - starts[r], 1);
  return std::min(r + 0.5 + (f - starts[r]) / span, static_cast<double>(starts.size()));
}

double MatrixSectionHeight(const PictureInput& in, const PictureOptions& o) {
  const engine::LocalMatrix& m = in.pair->matrix;
  if (m.rows == 0 || m.cols == 0) return 0;
  const double box_w = o.width - 2 * kMargin - 60;
  const double cell = std::min(box_w / m.cols, o.width * 0.6 / m.rows);
  return m.rows * cell + 70;
}

void DrawMatrix(cairo_t* cr, const PictureInput& in, const PictureOptions& o, double top) {
  const engine::LocalMatrix& m = in.pair->matrix;
  if (m.rows == 0 || m.cols == 0) return;
  const double box_w = o.width - 2 * kMargin - 60;
  const double cell = std::min(box_w / m.cols, o.width * 0.6 / m.rows);
  const double left = kMargin + 40, y0 = top + 8;
  const double w = m.cols * cell, h = m.rows * cell;
  // The cells as an image of cols x rows pixels, scaled up without smoothing.
  cairo_surface_t* image = cairo_image_surface_create(CAIRO_FORMAT_RGB24, m.cols, m.rows);
  cairo_surface_flush(image);
  unsigned char* data = cairo_image_surface_get_data(image);
  const int stride = cairo_image_surface_get_stride(image);
  const double range = m.max > m.min ? m.max - m.min : 1.0;
  const bool distance = m.kind == engine::LocalMatrix::Kind::kDistance;
  for (int r = 0; r < m.rows; ++r) {
    auto* px = reinterpret_cast<uint32_t*>(data + static_cast<size_t>(r) * stride);
    for (int c = 0; c < m.cols; ++c) {
      double t = (m.values[static_cast<size_t>(r) * m.cols + c] - m.min) / range;
      if (distance) t = 1 - t;  // bright = alike for every measure
      const Rgb rgb = Ramp(t);
      px[c] = (static_cast<uint32_t>(rgb.r * 255) << 16) |
              (static_cast<uint32_t>(rgb.g * 255) << 8) | static_cast<uint32_t>(rgb.b * 255);
    }
  }
  cairo_surface_mark_dirty(image);
  cairo_save(cr);
  cairo_translate(cr, left, y0);
  cairo_scale(cr, cell, cell);
  cairo_set_source_surface(cr, image, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_rectangle(cr, 0, 0, m.cols, m.rows);
  cairo_fill(cr);
  cairo_restore(cr);
  cairo_surface_destroy(image);

  // The alignment path.
  const int row_end = in.pair->first_frame + in.pair->query_frames;
  const int col_end = in.pair->match_frames;
  cairo_set_source_rgba(cr, 1.0, 0.15, 0.35, 0.95);
  cairo_set_line_width(cr, std::clamp(cell * 0.6, 1.5, 3.0));
  bool first = true;
  for (const auto& [i, j] : in.pair->score.path) {
    const double x = left + cell * AxisPosition(m.col_frames, col_end, j);
    const double y = y0 + cell * AxisPosition(m.row_frames, row_end, i);
    if (first) {
      cairo_move_to(cr, x, y);
      first = false;
    } else {
      cairo_line_to(cr, x, y);
    }
  }
  cairo_stroke(cr);
  // The matched segment of a partial match, under the matrix.
  if (in.pair->score.start_frame >= 0) {
    const double xs =
        left + cell * (AxisPosition(m.col_frames, col_end, in.pair->score.start_frame) - 0.5);
    const double xe =
        left + cell * (AxisPosition(m.col_frames, col_end, in.pair->score.end_frame) + 0.5);
    SetColor(cr, kMatchColor);
    cairo_rectangle(cr, xs, y0 + h + 3, std::max(xe - xs, 2.0), 6);
    cairo_fill(cr);
  }
  SetColor(cr, kInk);
  Text(cr, left, y0 + h + 24, 12,
       "match frames " + std::to_string(m.col_frames.front()) + "-" + std::to_string(col_end - 1) +
           " across; query frames " + std::to_string(m.row_frames.front()) + "-" +
           std::to_string(row_end - 1) + " down; bright = alike (" +
           std::string(engine::LocalMatrixKindName(m.kind)) + " " +
           std::to_string(m.min).substr(0, 6) + " to " + std::to_string(m.max).substr(0, 6) +
           "); path in red");
  // A colour bar beside the matrix.
  const double bar_x = left + w + 12;
  for (int k = 0; k < 64; ++k) {
    const Rgb c = Ramp(1.0 - k / 63.0);
    SetColor(cr, c);
    cairo_rectangle(cr, bar_x, y0 + h * k / 64.0, 10, h / 64.0 + 0.5);
    cairo_fill(cr);
  }
}

void DrawScene(cairo_t* cr, const PictureInput& in, const PictureOptions& o, double height) {
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_rectangle(cr, 0, 0, o.width, height);
  cairo_fill(cr);
  SetColor(cr, kInk);
  Text(cr, kMargin, 20, 15, in.title);
  double y = kTitleHeight;
  if (o.poses) y += DrawPoses(cr, in, o, y);
  if (o.matrix) DrawMatrix(cr, in, o, y);
}

}  // namespace

void ReleasePictureCaches() {
  cairo_debug_reset_static_data();
  FcFini();
}

int DisplayUpAxis(const Motion& motion) {
  if (motion.format == "bvh" || motion.format == "asf/amc") return 1;
  const PoseMatrix& positions = motion.positions;
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    if (!positions.row(f).allFinite()) continue;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int j = 0; j < motion.joint_count(); ++j) {
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::min<double>(lo[a], positions(f, 3 * j + a));
        hi[a] = std::max<double>(hi[a], positions(f, 3 * j + a));
      }
    }
    int best = 1;
    for (int a = 0; a < 3; ++a) {
      if (hi[a] - lo[a] > hi[best] - lo[best]) best = a;
    }
    return best;
  }
  return 1;
}

bool IsStageRoot(const Motion& motion) {
  const int n = motion.joint_count();
  const PoseMatrix& p = motion.positions;
  for (int j = 1; j < n; ++j) {
    if (motion.skeleton.joints[j].parent != 0) continue;
    double lo = 1e300, hi = 0;
    for (Eigen::Index f = 0; f < p.rows(); ++f) {
      const double d = (p.row(f).segment<3>(3 * j) - p.row(f).head<3>()).norm();
      if (!std::isfinite(d)) continue;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
    if (hi > lo + std::max(1e-3, 0.01 * hi)) return true;
  }
  return false;
}

cairo_surface_t* CreatePictureSurface(const std::filesystem::path& out, double width,
                                      double height) {
  if (out.extension() == ".svg") return cairo_svg_surface_create(out.c_str(), width, height);
  return cairo_image_surface_create(CAIRO_FORMAT_ARGB32, static_cast<int>(width),
                                    static_cast<int>(height));
}

Status FinishPictureFile(cairo_surface_t* surface, const std::filesystem::path& out) {
  cairo_status_t status = CAIRO_STATUS_SUCCESS;
  if (out.extension() == ".svg") {
    cairo_surface_finish(surface);
    status = cairo_surface_status(surface);
  } else {
    status = cairo_surface_write_to_png(surface, out.c_str());
  }
  cairo_surface_destroy(surface);
  if (status != CAIRO_STATUS_SUCCESS) {
    return Status::IOError(out.string(),
                           std::string("cannot write: ") + cairo_status_to_string(status));
  }
  return Status::Ok();
}

Status WritePicture(const PictureInput& in, const PictureOptions& o,
                    const std::filesystem::path& out) {
  const std::string ext = out.extension().string();
  if (ext != ".png" && ext != ".svg") {
    return Status::InvalidArgument(out.string(), "the picture must be a .png or .svg file");
  }
  double height = kTitleHeight + kMargin;
  if (o.poses) height += PoseSectionHeight(o);
  if (o.matrix) height += MatrixSectionHeight(in, o);
  height = std::ceil(height);
  cairo_surface_t* surface = CreatePictureSurface(out, o.width, height);
  cairo_t* cr = cairo_create(surface);
  DrawScene(cr, in, o, height);
  cairo_destroy(cr);
  return FinishPictureFile(surface, out);
}

}  // namespace mocapdb::cli
