# Client programs: each in its own folder with its own CMakeLists.txt (and its tests).
foreach(client replay drive driver monitor)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${client}/CMakeLists.txt)
    add_subdirectory(${client})
  endif()
endforeach()
