# libFuzzer targets (configure with the `fuzz` preset: clang, -fsanitize=fuzzer-no-link,address,
# undefined on everything, -fsanitize=fuzzer on the targets). Only core libraries, no Qt.
# Run them with scripts/fuzz.sh; seed corpora are in corpus/<target>/.
add_library(handeye_fuzz_support STATIC fuzzsupport.cpp)
target_link_libraries(handeye_fuzz_support PUBLIC handeye::project)
handeye_warnings(handeye_fuzz_support)

function(handeye_fuzzer name)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE handeye_fuzz_support ${ARGN})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  handeye_warnings(fuzz_${name})
endfunction()

handeye_fuzzer(project_open SQLite::SQLite3 opencv_core)
handeye_fuzzer(genome_json handeye::cgp)
handeye_fuzzer(coco_json handeye::interchange)
handeye_fuzzer(labelme_json handeye::interchange)
handeye_fuzzer(mask_import handeye::interchange)
handeye_fuzzer(image_import handeye::interchange)
handeye_fuzzer(csv_import handeye::localize handeye::mesh opencv_imgcodecs)
