# Libraries with no process of their own. Each sub-folder is one library;
# a layer depends only on the layers listed before it.
foreach(sub stats models transport io estimation data eval eval_run sim protocol datasets process vio frontend vio_sim asl render rendered_vio graph)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
