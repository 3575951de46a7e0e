#include "pointact/calibration/board.h"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace pointact::calibration {
namespace {

struct DictName {
  const char* name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME id;
};
const DictName kDicts[] = {{"DICT_4X4_50", cv::aruco::DICT_4X4_50},
                           {"DICT_4X4_100", cv::aruco::DICT_4X4_100},
                           {"DICT_5X5_50", cv::aruco::DICT_5X5_50},
                           {"DICT_5X5_100", cv::aruco::DICT_5X5_100},
                           {"DICT_6X6_50", cv::aruco::DICT_6X6_50},
                           {"DICT_6X6_250", cv::aruco::DICT_6X6_250},
                           {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL}};

cv::Ptr<cv::aruco::CharucoBoard> make_charuco(const BoardSpec& b) {
  for (const auto& d : kDicts) {
    if (b.dictionary == d.name) {
      return cv::aruco::CharucoBoard::create(b.squares_x, b.squares_y, static_cast<float>(b.square_m),
                                             static_cast<float>(b.marker_m), cv::aruco::getPredefinedDictionary(d.id));
    }
  }
  return nullptr;
}

cv::Mat grey(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat g;
  cv::cvtColor(image, g, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return g;
}

}  // namespace

std::string parse_board(const std::string& text, BoardSpec* out) {
  std::vector<std::string> f;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ':')) f.push_back(item);
  BoardSpec b;
  if (f.empty() || (f[0] != "chessboard" && f[0] != "charuco")) {
    return "board '" + text + "': starts with 'chessboard' or 'charuco'";
  }
  b.kind = f[0] == "chessboard" ? BoardSpec::Kind::kChessboard : BoardSpec::Kind::kCharuco;
  const std::size_t want = b.kind == BoardSpec::Kind::kChessboard ? 3 : 4;
  if (f.size() != want && !(b.kind == BoardSpec::Kind::kCharuco && f.size() == 5)) {
    return "board '" + text + "': expected " +
           (b.kind == BoardSpec::Kind::kChessboard ? "chessboard:SXxSY:SQUARE_M"
                                                   : "charuco:SXxSY:SQUARE_M:MARKER_M[:DICT]");
  }
  char x = 0;
  std::stringstream dims(f[1]);
  if (!(dims >> b.squares_x >> x >> b.squares_y) || x != 'x' || !dims.eof() || b.squares_x < 3 || b.squares_y < 3) {
    return "board '" + text + "': squares '" + f[1] + "' must be like 8x6 (at least 3 each)";
  }
  try {
    std::size_t used = 0;
    b.square_m = std::stod(f[2], &used);
    if (used != f[2].size()) throw std::invalid_argument(f[2]);
    if (b.kind == BoardSpec::Kind::kCharuco) {
      b.marker_m = std::stod(f[3], &used);
      if (used != f[3].size()) throw std::invalid_argument(f[3]);
    }
  } catch (const std::exception&) {
    return "board '" + text + "': sizes are numbers in metres";
  }
  if (!(b.square_m > 0 && b.square_m < 1)) return "board '" + text + "': square size must be in (0, 1) m";
  if (b.kind == BoardSpec::Kind::kCharuco) {
    if (!(b.marker_m > 0 && b.marker_m < b.square_m))
      return "board '" + text + "': marker must be smaller than the square";
    if (f.size() == 5) b.dictionary = f[4];
    const auto cb = make_charuco(b);
    if (cb && static_cast<int>(cb->dictionary->bytesList.rows) < b.squares_x * b.squares_y / 2) {
      return "board '" + text + "': " + std::to_string(b.squares_x * b.squares_y / 2) + " markers needed, " +
             b.dictionary + " has " + std::to_string(cb->dictionary->bytesList.rows);
    }
    if (!cb) {
      std::string known;
      for (const auto& d : kDicts) known += std::string(known.empty() ? "" : ", ") + d.name;
      return "board '" + text + "': unknown dictionary '" + b.dictionary + "' (known: " + known + ")";
    }
  }
  *out = b;
  return "";
}

std::string board_to_string(const BoardSpec& b) {
  std::ostringstream s;
  s << (b.kind == BoardSpec::Kind::kChessboard ? "chessboard:" : "charuco:") << b.squares_x << "x" << b.squares_y << ":"
    << b.square_m;
  if (b.kind == BoardSpec::Kind::kCharuco) s << ":" << b.marker_m << ":" << b.dictionary;
  return s.str();
}

cv::Point3f corner_object_point(const BoardSpec& b, int id) {
  const int cols = b.squares_x - 1;
  const int col = id % cols, row = id / cols;  // integer grid position, then metres
  return {static_cast<float>((col + 1) * b.square_m), static_cast<float>((row + 1) * b.square_m), 0.0f};
}

BoardDetection detect_board(const BoardSpec& b, const cv::Mat& image, int min_corners) {
  BoardDetection d;
  if (image.empty()) {
    d.problem = "empty image";
    return d;
  }
  const cv::Mat g = grey(image);
  if (b.kind == BoardSpec::Kind::kChessboard) {
    const cv::Size pattern(b.squares_x - 1, b.squares_y - 1);
    std::vector<cv::Point2f> px;
    if (!cv::findChessboardCorners(g, pattern, px, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      d.problem = "no " + std::to_string(pattern.width) + "x" + std::to_string(pattern.height) + " chessboard found";
      return d;
    }
    cv::cornerSubPix(g, px, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    // A chessboard's corner order is ambiguous under a half turn; keep the one whose first corner is
    // nearer the image's top-left, so the board frame follows the convention for a board seen upright.
    if (px.front().x + px.front().y > px.back().x + px.back().y) std::reverse(px.begin(), px.end());
    d.image_px = px;
    for (int i = 0; i < static_cast<int>(px.size()); ++i) d.ids.push_back(i);
  } else {
    const auto board = make_charuco(b);
    std::vector<int> marker_ids;
    std::vector<std::vector<cv::Point2f>> markers, rejected;
    auto params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    cv::aruco::detectMarkers(g, board->dictionary, markers, marker_ids, params, rejected);
    if (marker_ids.empty()) {
      d.problem = "no ArUco markers of " + b.dictionary + " found";
      return d;
    }
    cv::aruco::refineDetectedMarkers(g, board, markers, marker_ids, rejected);
    std::vector<cv::Point2f> px;
    std::vector<int> ids;
    cv::aruco::interpolateCornersCharuco(markers, marker_ids, g, board, px, ids, cv::noArray(), cv::noArray(), 2);
    if (static_cast<int>(ids.size()) < min_corners) {
      d.problem =
          std::to_string(ids.size()) + " ChArUco corners found, at least " + std::to_string(min_corners) + " needed";
      return d;
    }
    if (cv::aruco::testCharucoCornersCollinear(board, ids)) {
      d.problem = "the ChArUco corners found lie on one line";
      return d;
    }
    // interpolateCornersCharuco refines too, but leaves a half-pixel bias here; a second cornerSubPix
    // removes it (a 7x7 window was worse: it loses corners between markers in oblique views).
    cv::cornerSubPix(g, px, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    d.image_px = px;
    d.ids = ids;
  }
  for (const int id : d.ids) d.object_m.push_back(corner_object_point(b, id));
  // Consistency with the board plane: a corner interpolated from a misdetected marker (or pulled onto a
  // marker corner by the refinement) is far off the homography of the others. 3 px leaves room for lens
  // distortion across the board.
  if (d.ids.size() >= 6) {
    std::vector<cv::Point2f> plane;
    for (const auto& o : d.object_m) plane.emplace_back(o.x, o.y);
    std::vector<std::uint8_t> inlier;
    const cv::Mat H = cv::findHomography(plane, d.image_px, cv::RANSAC, 3.0, inlier);
    if (!H.empty()) {
      BoardDetection kept;
      for (std::size_t i = 0; i < d.ids.size(); ++i) {
        if (inlier[i] == 0) continue;
        kept.image_px.push_back(d.image_px[i]);
        kept.ids.push_back(d.ids[i]);
        kept.object_m.push_back(d.object_m[i]);
      }
      d.dropped_outliers = static_cast<int>(d.ids.size() - kept.ids.size());
      d.image_px = kept.image_px;
      d.ids = kept.ids;
      d.object_m = kept.object_m;
    }
  }
  if (b.kind == BoardSpec::Kind::kChessboard && d.dropped_outliers > 0) {
    d.problem = std::to_string(d.dropped_outliers) + " chessboard corners inconsistent with the board plane";
    return d;
  }
  if (static_cast<int>(d.ids.size()) < min_corners) {
    d.problem =
        std::to_string(d.ids.size()) + " consistent corners, at least " + std::to_string(min_corners) + " needed";
    return d;
  }
  if (b.kind == BoardSpec::Kind::kCharuco && d.dropped_outliers > 0 &&
      cv::aruco::testCharucoCornersCollinear(make_charuco(b), d.ids)) {
    d.problem = "the consistent ChArUco corners lie on one line";
    return d;
  }
  d.found = true;
  return d;
}

cv::Mat draw_board(const BoardSpec& b, int px_per_square) {
  const int w = (b.squares_x + 2) * px_per_square, h = (b.squares_y + 2) * px_per_square;
  cv::Mat img(h, w, CV_8UC1, cv::Scalar(255));
  cv::Mat inner = img(cv::Rect(px_per_square, px_per_square, b.squares_x * px_per_square, b.squares_y * px_per_square));
  if (b.kind == BoardSpec::Kind::kCharuco) {
    make_charuco(b)->draw(inner.size(), inner, 0, 1);
  } else {
    for (int y = 0; y < b.squares_y; ++y) {
      for (int x = 0; x < b.squares_x; ++x) {
        if ((x + y) % 2 == 0) {
          cv::rectangle(inner, cv::Rect(x * px_per_square, y * px_per_square, px_per_square, px_per_square),
                        cv::Scalar(0), cv::FILLED);
        }
      }
    }
  }
  return img;
}

}  // namespace pointact::calibration
