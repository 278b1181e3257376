#!/usr/bin/env bash
# Regenerates the seed corpora in fuzz/corpus/<target>/ (they are committed; run this only to
# change them). Needs a default build (build/bin/handeye), sqlite3, g++ and libopencv-dev.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
bin=$root/build/bin/handeye
[[ -x $bin ]] || { echo "make_corpus: build/bin/handeye is missing (cmake --preset default && ninja -C build handeye)" >&2; exit 1; }
corpus=$root/fuzz/corpus
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Small images and masks in every format the importers read, matching the fuzz fixture
# (image "img" 32x24 BGR, "grey" 16x16).
cat > "$tmp/images.cpp" <<'CPP'
#include <handeye/testsupport/exifjpeg.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <fstream>
#include <string>
#include <vector>
int main(int, char** argv) {
  const std::string dir = argv[1];
  cv::Mat img(24, 32, CV_8UC3);
  cv::randu(img, 0, 256);
  cv::Mat grey(16, 16, CV_8UC1);
  cv::randu(grey, 0, 256);
  cv::Mat mask = cv::Mat::zeros(24, 32, CV_8UC1);
  cv::circle(mask, {12, 10}, 6, 255, -1);
  cv::Mat rgba;
  cv::cvtColor(img, rgba, cv::COLOR_BGR2BGRA);
  cv::Mat img16;
  img.convertTo(img16, CV_16UC3, 257);
  cv::imwrite(dir + "/img.png", img);
  cv::imwrite(dir + "/grey.png", grey);
  cv::imwrite(dir + "/img16.png", img16);
  cv::imwrite(dir + "/rgba.png", rgba);
  cv::imwrite(dir + "/img.jpg", img, {cv::IMWRITE_JPEG_QUALITY, 50});
  cv::imwrite(dir + "/grey.jpg", grey);
  cv::imwrite(dir + "/img.bmp", img);
  cv::imwrite(dir + "/img.tif", img);
  cv::imwrite(dir + "/grey.tif", grey);
  cv::imwrite(dir + "/mask.png", mask);
  cv::imwrite(dir + "/mask.bmp", mask);
  cv::imwrite(dir + "/mask_rgba.png", [&] { cv::Mat m; cv::cvtColor(mask, m, cv::COLOR_GRAY2BGRA); return m; }());
  cv::imwrite(dir + "/mask_bilevel.png", mask, {cv::IMWRITE_PNG_BILEVEL, 1});
  // Label images: grey 1 and 2 with no zero (ilastik's export), colours on black (CVAT's).
  cv::Mat labels(24, 32, CV_8UC1, cv::Scalar(1));
  labels(cv::Rect(0, 0, 12, 24)).setTo(2);
  cv::imwrite(dir + "/labels.png", labels);
  cv::Mat colours(24, 32, CV_8UC3, cv::Scalar(0, 0, 0));
  colours(cv::Rect(0, 0, 12, 24)).setTo(cv::Scalar(83, 50, 250));
  colours(cv::Rect(12, 0, 12, 24)).setTo(cv::Scalar(255, 221, 51));
  cv::imwrite(dir + "/colours.png", colours);
  // A JPEG whose EXIF says "turn 90 degrees clockwise" (Orientation 6), as cameras write them.
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, 50});
  jpeg = handeye::testsupport::withExifOrientation(jpeg, 6);
  std::ofstream(dir + "/exif6.jpg", std::ios::binary).write(reinterpret_cast<const char*>(jpeg.data()), jpeg.size());
  return 0;
}
CPP
g++ -std=c++17 -O1 -I "$root/tests/support/include" "$tmp/images.cpp" -o "$tmp/images" $(pkg-config --cflags --libs opencv4)
mkdir -p "$tmp/img"
"$tmp/images" "$tmp/img"

rm -rf "$corpus"
mkdir -p "$corpus"/{project_open,genome_json,coco_json,labelme_json,mask_import,image_import,csv_import}

# image_import: first byte selects the extension (0 png, 1 jpg, 2 bmp, 3 tif).
i=0
for f in img.png grey.png img16.png rgba.png:0 img.jpg:1 grey.jpg:1 img.bmp:2 img.tif:3 grey.tif:3 exif6.jpg:1; do
  name=${f%%:*}; sel=${f#*:}; [[ $sel == "$f" ]] && sel=0
  { printf "\\x0$sel"; cat "$tmp/img/$name"; } > "$corpus/image_import/seed$i"; i=$((i + 1))
done
for f in mask.png mask.bmp mask_rgba.png mask_bilevel.png img.jpg labels.png colours.png; do cp "$tmp/img/$f" "$corpus/mask_import/$f"; done

# project_open: small page size keeps the seeds small; one WAL-mode file, one v1-schema file,
# one with a run.
mkdir -p "$tmp/pimg" "$tmp/pmask"
cp "$tmp/img/img.png" "$tmp/pimg/img.png"; cp "$tmp/img/grey.png" "$tmp/pimg/grey.png"
cp "$tmp/img/mask.png" "$tmp/pmask/img.png"
p=$tmp/p.handeye
"$bin" project create "$p" >/dev/null
"$bin" project import-images "$p" "$tmp/pimg" >/dev/null
"$bin" project import-masks "$p" "$tmp/pmask" --class hand >/dev/null
sqlite3 "$p" "INSERT INTO runs (status, seed, class_name, engine_version, settings, dataset, result)
  VALUES ('finished', 7, 'hand', '1', '{\"islands\":1}', '{\"train\":[1]}', '{\"evaluations\":10}');
  INSERT INTO run_generations (run_id, island, generation, evaluations, best_fitness, mean_fitness, seconds)
  VALUES (1, 0, 1, 5, 0.5, 0.6, 0.1);
  INSERT INTO artefacts (kind, name, meta, data) VALUES ('genome', 'g', '{}', x'7b7d');" 
shrink() { sqlite3 "$1" "PRAGMA journal_mode = DELETE; PRAGMA page_size = 512; VACUUM;" >/dev/null; }
shrink "$p"; cp "$p" "$corpus/project_open/full.handeye"
cp "$p" "$tmp/v1.handeye"
sqlite3 "$tmp/v1.handeye" "DROP TABLE run_generations; DROP TABLE run_bests; DROP TABLE run_checkpoints;
  DROP TABLE runs; PRAGMA user_version = 1; VACUUM;"
cp "$tmp/v1.handeye" "$corpus/project_open/v1.handeye"
"$bin" project create "$tmp/empty.handeye" >/dev/null; shrink "$tmp/empty.handeye"
cp "$tmp/empty.handeye" "$corpus/project_open/empty.handeye"

# genome_json: small genomes of the stored format.
cat > "$corpus/genome_json/add_gauss.json" <<'J'
{"format":"handeye-cgp-genome","version":1,"threshold":128.5,"inverted":false,"nodes":[{"f":"add","c0":1,"c1":2,"p0":0.0,"p1":0,"p2":0,"gf":0,"go":0},{"f":"gauss","c0":1,"c1":1,"p0":1.5,"p1":2,"p2":-3,"gf":1,"go":2},{"f":"INP","c0":1,"c1":1,"p0":0.0,"p1":0,"p2":0,"gf":0,"go":0},{"f":"SKIP","c0":2,"c1":3,"p0":0.0,"p1":5,"p2":0,"gf":0,"go":0}]}
J
cat > "$corpus/genome_json/inverted.json" <<'J'
{"format":"handeye-cgp-genome","version":1,"threshold":-3.25,"inverted":true,"nodes":[{"f":"const","c0":1,"c1":1,"p0":255.0,"p1":0,"p2":0,"gf":0,"go":0},{"f":"sobel","c0":1,"c1":2,"p0":0.0,"p1":3,"p2":1,"gf":0,"go":0}]}
J
printf '{"format":"handeye-cgp-genome","version":1}' > "$corpus/genome_json/no_nodes.json"

# coco_json: RLE (string and list) and polygons for the fixture's images.
cat > "$corpus/coco_json/rle.json" <<'J'
{"images":[{"id":1,"file_name":"img.png","width":32,"height":24},{"id":2,"file_name":"sub/grey.jpg","width":16,"height":16}],"categories":[{"id":1,"name":"hand"},{"id":2,"name":"cup"}],"annotations":[{"id":1,"image_id":1,"category_id":1,"iscrowd":1,"segmentation":{"size":[24,32],"counts":"c03e04M3N1O1N2O0000000000001O0O2N1O1N3Mg0"}},{"id":2,"image_id":2,"category_id":2,"iscrowd":1,"segmentation":{"size":[16,16],"counts":[10,20,30,196]}}]}
J
cat > "$corpus/coco_json/polygons.json" <<'J'
{"images":[{"id":7,"file_name":"img.png","width":32,"height":24}],"categories":[{"id":3,"name":"hand"}],"annotations":[{"id":1,"image_id":7,"category_id":3,"iscrowd":0,"bbox":[2,2,10,8],"area":80,"segmentation":[[2,2,12,2,12,10,2,10],[20.5,3.5,30,3.5,25,20]]},{"id":2,"image_id":7,"category_id":3,"segmentation":[[0,0,32,0,32,24]]}]}
J
# This version's export: one object per annotation, the labelled categories per image (an
# empty mask for category 2), and an earlier version's even-odd polygons with a hole.
cat > "$corpus/coco_json/labelled.json" <<'J'
{"info":{"description":"exported by handeye","handeye_objects":true},"images":[{"id":1,"file_name":"img.png","width":32,"height":24,"handeye_labelled_category_ids":[1,2]}],"categories":[{"id":1,"name":"hand"},{"id":2,"name":"cup"}],"annotations":[{"id":1,"image_id":1,"category_id":1,"iscrowd":0,"segmentation":[[2,2,12,2,12,10,2,10]]}]}
J
cat > "$corpus/coco_json/old_holes.json" <<'J'
{"info":{"description":"exported by handeye"},"images":[{"id":1,"file_name":"img.png","width":32,"height":24}],"categories":[{"id":1,"name":"hand"}],"annotations":[{"id":1,"image_id":1,"category_id":1,"iscrowd":0,"segmentation":[[2,2,20,2,20,20,2,20],[5,5,9,5,9,9,5,9]]}]}
J
# Numbers out of range (get<int>() of them was undefined behaviour before the checks); a number
# beyond a double (the parser's out_of_range escaped as an exception before).
printf '{"images":[{"id":1e3032,"file_name":"img.png","width":32,"height":24}],"categories":[],"annotations":[]}' > "$corpus/coco_json/beyond_double.json"
printf '{"images":[{"id":1,"file_name":"img.png","width":1e12,"height":24}],"categories":[{"id":1,"name":"hand"}],"annotations":[]}' > "$corpus/coco_json/huge_width.json"
printf '{"images":[{"id":1e30,"file_name":"img.png","width":32,"height":24}],"categories":[{"id":1e20,"name":"hand"}],"annotations":[{"id":1,"image_id":1e30,"category_id":1e20,"segmentation":{"size":[24,32],"counts":[1e15]}}]}' > "$corpus/coco_json/huge_ids.json"
# labelme_json: every shape type.
cat > "$corpus/labelme_json/shapes.json" <<'J'
{"version":"5.2.1","imagePath":"..\\images\\img.jpg","imageWidth":32,"imageHeight":24,"imageData":null,"shapes":[{"label":"hand","shape_type":"rectangle","points":[[1,2],[9,9]]},{"label":"hand","shape_type":"polygon","points":[[10,10],[20,10],[20,20],[10,20]]},{"label":"cup","shape_type":"circle","points":[[25,12],[28,12]]},{"label":"hand","shape_type":"point","points":[[5,5]]},{"label":"hand","points":[[3,3],[6,3],[6,6]]},{"label":"hand","shape_type":null,"points":[[1,20],[4,20],[4,23]]},{"label":"cup","shape_type":"mask","points":[[28,2],[30,3]],"mask":"iVBORw0KGgoAAAANSUhEUgAAAAMAAAACCAAAAAC4HznGAAAAEElEQVR42mNkYGRgYGRkAAAAGwAFMTkHXgAAAABJRU5ErkJggg=="}]}
J
cat > "$corpus/labelme_json/grey.json" <<'J'
{"imagePath":"grey.png","imageWidth":16,"imageHeight":16,"shapes":[{"label":"hand","shape_type":"polygon","points":[[0,0],[15,0],[15,15]]}]}
J
printf '{"imagePath":"img.png","imageWidth":-1e999,"shapes":[]}' > "$corpus/labelme_json/beyond_double.json"
# csv_import: the first byte picks the file (0 a dataset, 1 frames.csv, 2 views.csv, 3
# approach.csv, 4 ground_truth.xyz), the rest is its content.
csv_seed() { { printf "\\x0$1"; cat; } > "$corpus/csv_import/$2"; }
features=v0,v1,v2,v3,v4,v5,v6,v7,v8,v9,v10,v11,v12
csv_seed 0 dataset <<C
$features,p0,p1,p2,split,point
160,120,150,118,-10,0,0,-20,5,3,0,0,0,-0.3,0.1,0.02,train,0
161,121,151,119,-11,1,0,-21,5,3,0,0,0,-0.31,0.11,0.02,test,1
C
csv_seed 0 dataset_semicolon < <(printf '\xef\xbb\xbfv12;v11;v10;v9;v8;v7;v6;v5;v4;v3;v2;v1;v0;p2;p1;p0\r\n0;0;0;3;5;-20;0;0;-10;118;150;120;160;0,02;0,1;-0,3\r\n')
csv_seed 1 frames <<C
frame,v4,v5,v6,v7,v8,v9,v10,v11,v12,p0,p1,p2,point
f0001,-10,0,0,-20,5,3,0,0,0,-0.3,0.1,0.02,4
f0002,-10,0,0,-20,5,3,0,0,0,,,,-1
C
views=$(printf 'view,qw,qx,qy,qz,fx,fy,cx,cy'; for j in 0 1 2 3 4 5 6 7; do for i in 0 1 2 3 4 5 6 7; do printf ',d%s%s' $j $i; done; done)
depth() { for z in $(seq 64); do printf ',%s' "$1"; done; }
csv_seed 2 views < <(printf '%s\n0,1,0,0,0,10,10,4,4%s\n1,0.7071068,0.7071068,0,0,10,10,4,4%s\n' "$views" "$(depth 120.5)" "$(depth nan)")
csv_seed 3 approach < <(printf 'frame,qw,qx,qy,qz,distance_mm\n0,1,0,0,0,120\n1,0.9238795,0,0.3826834,0,80.5\n')
csv_seed 4 ground_truth < <(printf '# x y z in mm\n1 2 3\n-4.5 0 1e2\n')
du -sh "$corpus"/*
