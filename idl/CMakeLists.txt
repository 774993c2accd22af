# The message vocabulary: every .idl here is compiled by fastddsgen at build time into
# ${CMAKE_CURRENT_BINARY_DIR}/gen (never committed) and built into the library coopnav_msgs.
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(IDL_FILES Common Localization Runtime Vio Graph Liveliness)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${GEN_DIR})
set(GEN_SOURCES)
set(GEN_ALL)
foreach(name ${IDL_FILES})
  set(outs ${GEN_DIR}/${name}.h ${GEN_DIR}/${name}.cxx
           ${GEN_DIR}/${name}PubSubTypes.h ${GEN_DIR}/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${FASTDDSGEN} -replace -d ${GEN_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl > ${GEN_DIR}/${name}.log
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl ${CMAKE_CURRENT_SOURCE_DIR}/Common.idl
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "fastddsgen ${name}.idl")
  list(APPEND GEN_SOURCES ${GEN_DIR}/${name}.cxx ${GEN_DIR}/${name}PubSubTypes.cxx)
  list(APPEND GEN_ALL ${outs})
endforeach()
add_custom_target(coopnav_idl_generated DEPENDS ${GEN_ALL})
set(COOPNAV_IDL_GEN_DIR ${GEN_DIR} PARENT_SCOPE)
set(COOPNAV_IDL_SOURCES ${GEN_SOURCES} PARENT_SCOPE)
if(COOPNAV_BUILD_FUZZERS)
  return()  # fuzz/ builds the types itself
endif()

add_library(coopnav_msgs STATIC ${GEN_SOURCES})
target_include_directories(coopnav_msgs SYSTEM PUBLIC ${GEN_DIR})
target_link_libraries(coopnav_msgs PUBLIC fastcdr fastrtps)
set_target_properties(coopnav_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)
