#pragma once
// Import and export between a project and files other tools read and write: folders of images,
// folders of mask PNGs, COCO instance JSON (RLE or polygons) and labelme JSON. The CLI
// (`handeye project import-images|import-masks|export-masks ...`) and the labeler page call
// these same functions. No Qt.
//
// Every import checks all its input first and writes nothing when any of it is wrong; every
// export writes each file through a temporary file and a rename, so a failed export never
// leaves a half-written file behind.
//
// Coordinates: COCO polygons and bboxes use pixel corners (pixel (x, y) covers [x, x+1) x
// [y, y+1)); labelme points are pixel centres (as labelme draws them) and are shifted by half a
// pixel on import. RLE is the exact format; polygons are exact for objects without holes (their
// vertices lie on the crack boundary, which pycocotools and handeye fill to the same pixels).

#include <handeye/common/result.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace handeye::interchange {

/// Called after each item is committed: its name, how many are done, how many in total.
using Progress = std::function<void(const std::string& name, int done, int total)>;

/// True when the extension (any case) is one of imaging::imageExtensions().
bool isImageFile(const std::filesystem::path& file);

/// Image files (by extension) directly in `dir`, sorted by file name. Fails with
/// "folder 'x' does not exist", "'x' is not a folder" or
/// "folder 'x' has no images (png, jpg, jpeg, bmp, tif, tiff, webp, pgm, ppm, pnm)".
Result<std::vector<std::filesystem::path>> listImageFiles(const std::filesystem::path& dir);

/// An image of an import whose pixels the project already stores under another name: the
/// project keeps one image per content, so it is not imported (and not reported as imported).
struct SamePixels {
  std::string name;      ///< the file stem that was not imported
  std::string existing;  ///< the name the project stores these pixels under
};

/// Imports every image of `dir` under its file stem. Decodes and checks all files first
/// ("image 'x/b.png' does not decode", two files with one stem, a stem the project already
/// uses for other pixels, too large): on any error nothing is written. Then commits each image
/// in its own transaction and calls `onImported` after each commit. Re-importing identical
/// pixels under the same name is a no-op that still counts. An image whose pixels are already
/// stored under another name (or earlier in the same folder) is not imported: it is appended to
/// `samePixels` (when given) and `onImported` is not called for it. Returns the number of images
/// imported.
Result<int> importImages(project::Project& project, const std::filesystem::path& dir,
                         project::Role role = project::Role::Train, Progress onImported = {},
                         std::vector<SamePixels>* samePixels = nullptr);

/// Outcome of a mask import.
struct MaskImport {
  int imported = 0;                  ///< masks saved as new revisions
  std::vector<std::string> skipped;  ///< files (or entries) that match no project image
  std::vector<std::string> warnings; ///< other things ignored, e.g. unsupported labelme shapes
};

/// Imports mask files of `dir` as the class `className` (created if missing): a mask belongs
/// to the image with the same file stem (or that stem plus a dataset suffix such as _mask).
/// `values` says which pixels are the class (imaging::readMask): by default any non-zero pixel
/// of a 0/non-zero mask, with a label image refused until its labels are chosen; but when the
/// label map of an export lies in `dir` or one folder up and names the class (CVAT's
/// labelmap.txt: its colour; labelme2voc's class_names.txt: its line's index), those labels
/// are taken, and a warning says so. Every mask is
/// checked first ("mask 'm/img_004.png' is 640x480 but its image 'img_004' is 320x240",
/// "does not decode", "holds several labels"); on error nothing is written. With chosen
/// labels, masks that hold none of them are imported empty (a warning counts them), and a
/// folder where no mask holds them is an error. Masks are saved in one transaction with note
/// "import"; masks without an image are listed in `skipped`.
Result<MaskImport> importMasks(project::Project& project, const std::filesystem::path& dir,
                               const std::string& className, Progress onImported = {},
                               imaging::MaskValues values = {});

/// Writes the latest mask of each image as `dir/<class>/<image>.png` (0/255), for one class or
/// all classes when `className` is empty. Returns the number of files written. Fails for an
/// unknown class ("class 'x' does not exist") or an unwritable folder.
Result<int> exportMasks(project::Project& project, const std::filesystem::path& dir,
                        const std::string& className = {});

/// Writes every project image as `dir/<image>.png` (lossless). Returns the number written.
Result<int> exportImages(project::Project& project, const std::filesystem::path& dir);

/// What a COCO export wrote.
struct CocoExport {
  int images = 0;       ///< entries in "images" (every project image)
  int objects = 0;      ///< annotations: one per 8-connected component of a latest mask
  int filledHoles = 0;  ///< polygons only: objects written without their holes
  int holeImages = 0;   ///< polygons only: the images those objects are in
};

/// Writes a COCO instances JSON: images (file_name "<image>.png"), categories (one per class,
/// or only `className`), and one annotation per object (8-connected component) of each latest
/// mask, with iscrowd 0, bbox [x, y, w, h], area and either an RLE segmentation {"size": [h, w],
/// "counts": "<pycocotools string>"} or, with `polygons`, the object's outer boundary (COCO
/// polygons cannot hold holes: pycocotools unions an object's polygons; the objects whose holes
/// were filled are counted in the result). Each image lists the categories it has a mask for in
/// "handeye_labelled_category_ids", so that an image labelled as holding none of a class keeps
/// its empty mask through importCoco (other readers ignore the field).
Result<CocoExport> exportCoco(project::Project& project, const std::filesystem::path& file,
                              const std::string& className = {}, bool polygons = false);

/// Reads a COCO instances JSON back: images are matched to project images by file stem
/// (unmatched ones are listed in `skipped`), categories become classes (created if missing;
/// only `className` when it is non-empty), RLE (compressed string or uncompressed list) and
/// polygon segmentations are decoded and the annotations of one (image, category) united. An
/// annotation's polygons are united as pycocotools does (each filled on its own), except in
/// files of earlier handeye versions, whose holes were polygons of their own (even-odd). An
/// image's "handeye_labelled_category_ids" (written by exportCoco) gives the categories with no
/// annotation there an empty mask. Polygon coordinates within 2 % of a side outside their
/// image are moved onto its edge, as pycocotools clips them (a warning counts them); farther
/// out they are an error. Sizes are checked against the project images. Nothing is
/// written on any error; otherwise all masks are saved in one transaction with note
/// "import coco".
Result<MaskImport> importCoco(project::Project& project, const std::filesystem::path& file,
                              const std::string& className = {}, Progress onImported = {});

/// Reads labelme JSON (one file or every *.json in a folder): shapes of type polygon,
/// rectangle and circle are filled, and mask shapes (a base64 PNG over a box, labelme 5.3 on)
/// copied, into the mask of their `label` (only `className` when it is
/// non-empty; classes are created if missing); `imagePath` is matched to a project image by
/// stem. Errors name the file: "labelme 'a.json': polygon 2 has point (700, 20) outside the
/// 640x480 image", "labelme 'a.json' is not valid JSON: <parser message>". Nothing is saved on
/// any error; otherwise one transaction with note "import labelme".
Result<MaskImport> importLabelme(project::Project& project, const std::filesystem::path& path,
                                 const std::string& className = {}, Progress onImported = {});

/// Writes `bytes` to `file` through a temporary file in the same folder and a rename.
Result<void> writeFileAtomically(const std::filesystem::path& file, const std::string& bytes);

}  // namespace handeye::interchange
