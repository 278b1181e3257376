# Mesh page test (QtTest, offscreen): the real page, VTK offscreen on an own Xvfb when there is no
# display, a temporary project with simulated recordings.
if(TARGET handeye_mesh_widget)
  add_executable(test_mesh_page test_mesh_page.cpp)
  target_link_libraries(test_mesh_page PRIVATE handeye::mesh_widget handeye::project Qt6::Test Qt6::Widgets)
  set_target_properties(test_mesh_page PROPERTIES AUTOMOC ON)
  handeye_warnings(test_mesh_page)
  add_test(NAME test_mesh_page COMMAND test_mesh_page)
  set_tests_properties(test_mesh_page PROPERTIES TIMEOUT 120 ENVIRONMENT "QT_QPA_PLATFORM=offscreen")
endif()
