# Segmentation benchmark: composited photographs (task generator), the random-forest baseline
# and the scorer used by run.sh. OpenCV by explicit components only (DESIGN.md pitfalls).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs ml)
add_executable(handeye_segbench segbench.cpp)
target_link_libraries(handeye_segbench PRIVATE handeye::cgp opencv_core opencv_imgproc opencv_imgcodecs opencv_ml)
handeye_warnings(handeye_segbench)
