// Calibration targets: a chessboard or a ChArUco board (OpenCV 4.6 contrib aruco), their object points
// in the board frame and their detection in an image. Board frame (OpenCV ≥ 4.6, pinned by a test):
// origin at the top-left, +x to the right along the first row, +y down the columns, +z into the board.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace pointact::calibration {

struct BoardSpec {
  enum class Kind { kChessboard, kCharuco } kind = Kind::kCharuco;
  int squares_x = 0, squares_y = 0;  ///< squares along x and y (a chessboard has (x−1)×(y−1) inner corners)
  double square_m = 0;               ///< square side
  double marker_m = 0;               ///< ChArUco marker side
  std::string dictionary = "DICT_4X4_50";
  /// Inner corner count.
  int corners() const { return (squares_x - 1) * (squares_y - 1); }
  /// Board outline in the board frame: [0, squares_x·square] × [0, squares_y·square].
  double width_m() const { return squares_x * square_m; }
  double height_m() const { return squares_y * square_m; }
};

/// "chessboard:SXxSY:SQUARE_M" or "charuco:SXxSY:SQUARE_M:MARKER_M[:DICT]" (squares, not corners), e.g.
/// "charuco:8x6:0.03:0.022:DICT_4X4_50". "" on success, else the problem.
std::string parse_board(const std::string& text, BoardSpec* out);
std::string board_to_string(const BoardSpec& b);

/// Inner corner i at (x, y) = ((i mod (SX−1)) + 1, (i div (SX−1)) + 1) · square: row by row from the
/// top-left, for both kinds (ChArUco corner ids use the same numbering).
cv::Point3f corner_object_point(const BoardSpec& b, int id);

struct BoardDetection {
  bool found = false;
  std::string problem;                ///< why not found
  std::vector<cv::Point2f> image_px;  ///< refined corner positions (pixel centres at integers)
  std::vector<int> ids;               ///< corner ids, matching corner_object_point
  std::vector<cv::Point3f> object_m;  ///< object points of ids
  int dropped_outliers = 0;           ///< corners off the board-plane homography by > 3 px (removed)
};

/// Detects the board in an 8-bit grey or BGR image with sub-pixel refinement. A chessboard must be seen
/// whole; a ChArUco board needs at least `min_corners` corners, not all on one line. Corners inconsistent
/// with one board plane are dropped.
BoardDetection detect_board(const BoardSpec& b, const cv::Mat& image, int min_corners = 6);

/// The ChArUco board's printable image (white margin of one square), `px_per_square` pixels per square.
cv::Mat draw_board(const BoardSpec& b, int px_per_square);

}  // namespace pointact::calibration
