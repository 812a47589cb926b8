#pragma once
/// \file
/// 2D face landmarks and the files they come in: 300-W `.pts`, Face Synthetics `_ldmks.txt` (also the
/// layout of furrow's datasets), and simple JSON / CSV tables of predictions; the iBUG 68-point markup,
/// its 70-point form with pupils, and a documented mapping from WFLW's 98 points; eye-state labels and
/// subset lists for evaluation.
///
/// Coordinates are pixels, x to the right and y down, as the file stores them: furrow adds no offset
/// (300-W's values are often taken as 1-based; see docs/eval.md). Point indices are 0-based everywhere:
/// 300-W's outer eye corners 37 and 46 are furrow's 36 and 45.

#include <furrow/core/atomic_file.h>
#include <furrow/core/types.h>

#include <array>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>

namespace furrow {

/// The landmarks of one face: #L x 2 float64, (x, y) in pixels, in the markup's point order.
using Landmarks = MatrixX2dR;

/// Landmark sets keyed by image name (`landmark_key`: the file stem, `_ldmks` removed), sorted.
using LandmarkTable = std::map<std::string, Landmarks>;

inline constexpr Index kIbug68 = 68;  ///< the iBUG / 300-W markup
inline constexpr Index kIbug70 = 70;  ///< iBUG 68 + the two pupils (Face Synthetics: 68 = right, 69 = left)
inline constexpr Index kWflw98 = 98;  ///< WFLW's markup

// ---- files ------------------------------------------------------------------------------------------

/// Parses a 300-W `.pts` file: an optional `version: 1` line, `n_points: N`, `{`, N lines `x y`, `}`.
/// Blank lines and CRLF line ends are accepted. `name` is used in messages.
/// \throws InvalidInput naming the line (`a.pts:7: ...`) for a missing header, a count that does not
///   match the points, a malformed, missing or extra number, or a NaN / infinite coordinate.
Landmarks parse_pts(std::string_view text, const std::string& name = "<pts>");

/// Reads a `.pts` file. \throws IoError if it cannot be read; InvalidInput as parse_pts.
Landmarks read_pts(const std::filesystem::path& path);

/// `.pts` text of `landmarks` (`version: 1`, `n_points`, braces; shortest round-trip decimals).
/// \throws InvalidInput if a coordinate is not finite or there are no points.
std::string format_pts(const Landmarks& landmarks);

/// Writes a `.pts` file through a temporary file. \throws InvalidInput as format_pts; IoError if it cannot
/// be written or exists and overwrite is forbid.
void write_pts(const std::filesystem::path& path, const Landmarks& landmarks, Overwrite overwrite = Overwrite::forbid);

/// Parses a Face Synthetics `_ldmks.txt`: one `x y` line per point (70 in the dataset), blank lines ignored.
/// \throws InvalidInput naming the line for a malformed or non-finite number, or a file without points.
Landmarks parse_ldmks_txt(std::string_view text, const std::string& name = "<ldmks>");

/// Reads an `_ldmks.txt` file. \throws IoError / InvalidInput as parse_ldmks_txt.
Landmarks read_ldmks_txt(const std::filesystem::path& path);

/// Parses a JSON table of landmarks: an object whose keys are image names and whose values are arrays of
/// `[x, y]` pairs, `{"image_0010": [[611.3, 272.8], ...], ...}`. Keys go through landmark_key, so
/// `"img/a.png"` is `a`. \throws InvalidInput naming the key and point for anything else (with line and
/// column for malformed JSON), non-finite values, duplicate keys or an empty table.
LandmarkTable parse_landmark_json(std::string_view text, const std::string& name = "<json>");

/// Parses a CSV table of landmarks: a header `image,point,x,y`, then one row per point. Each image's
/// points must be 0..L-1, each exactly once, in any row order. \throws InvalidInput naming the line.
LandmarkTable parse_landmark_csv(std::string_view text, const std::string& name = "<csv>");

/// Reads landmarks from a folder or a file:
/// - a folder: every `*.pts` and `*_ldmks.txt` directly in it (other files are ignored), keyed by name;
/// - `*.pts` / `*_ldmks.txt`: one entry; `*.json` / `*.csv`: the tables above.
/// \throws IoError if the path does not exist or a file cannot be read; InvalidInput for an unknown file
///   type, a folder without landmark files, two files for the same key, or a malformed file.
LandmarkTable read_landmarks(const std::filesystem::path& path);

/// The key of an image or landmark file name: the last path component without `_ldmks.txt`, or without
/// a known extension (.pts .txt .json .csv .png .jpg .jpeg .ppm .pgm .bmp .tif .tiff .exr).
/// `"data/000012_ldmks.txt"` -> `"000012"`, `"einstein.jpg"` -> `"einstein"`, `"a.b"` -> `"a.b"`.
std::string landmark_key(std::string_view name);

// ---- markups ----------------------------------------------------------------------------------------

/// The 68 iBUG points of a 68- or 70-point set (the first 68 rows). `what` names it in messages.
/// \throws InvalidInput for any other count (the message mentions wflw98_to_ibug70 for 98 points).
Landmarks ibug68_points(const Landmarks& landmarks, const std::string& what = "landmarks");

/// For each iBUG point 0..67, the WFLW point it is taken from: jaw 0..16 <- WFLW 0, 2, ..., 32; brows
/// 17..26 <- the upper brow edges 33..37 and 42..46; nose 27..35 <- 51..59; eyes 36..41 <- 60, 61, 63, 64,
/// 65, 67 and 42..47 <- 68, 69, 71, 72, 73, 75; mouth 48..67 <- 76..95. Points are picked, not
/// interpolated, so the lids' 37/38 (thirds of the lid) come from WFLW's quarter points 61/63: an
/// approximation documented in docs/eval.md.
const std::array<Index, 68>& wflw98_to_ibug68_indices();

/// A 98-point WFLW set as 70 points: the 68 above, then the pupils WFLW 96 (right eye) and 97 (left).
/// \throws InvalidInput if `wflw` does not have 98 rows.
Landmarks wflw98_to_ibug70(const Landmarks& wflw, const std::string& what = "landmarks");

// ---- labels and subsets -----------------------------------------------------------------------------

/// The eye state of an image, for the eye-opening error. Left and right are the subject's (iBUG's right
/// eye is points 36..41, on the image's left in a frontal face).
enum class EyeLabel {
  open,        ///< not scored by the eye-opening error
  closed,      ///< both eyes closed: error = mean aperture of both eyes
  wink_left,   ///< the subject's left eye (42..47) closed: error = its aperture
  wink_right,  ///< the subject's right eye (36..41) closed: error = its aperture
};

using EyeLabels = std::map<std::string, EyeLabel>;  ///< keyed by landmark_key

/// "open", "closed", "wink_left", "wink_right".
std::string_view to_string(EyeLabel label);

/// Parses an eye-label CSV: rows `image,label` (label one of open, closed, wink_left, wink_right), an
/// optional header `image,label`, blank lines ignored. \throws InvalidInput naming the line for an unknown
/// label, a wrong column count, or an image listed twice.
EyeLabels parse_eye_labels(std::string_view text, const std::string& name = "<labels>");

/// Reads an eye-label CSV. \throws IoError / InvalidInput as parse_eye_labels.
EyeLabels read_eye_labels(const std::filesystem::path& path);

/// A named subset of images (300-W's common / challenging, a list of winks, ...).
struct Subset {
  std::string name;
  std::set<std::string> images;  ///< landmark keys
};

/// Parses a subset list: one image name per line (keys via landmark_key), blank lines and `#` comments
/// ignored. \throws InvalidInput for an empty list or an image listed twice.
Subset parse_subset(std::string_view text, const std::string& subset_name, const std::string& name = "<subset>");

/// Reads a subset list; its name is the file stem (`common.txt` -> "common").
Subset read_subset(const std::filesystem::path& path);

}  // namespace furrow
