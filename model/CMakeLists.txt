# model/: the motion model (Status and Result, Skeleton, Motion), the bottom target every layer
# links. It uses the standard library and Eigen only.
add_library(mocapdb_model status.cc motion.cc)
target_include_directories(mocapdb_model PUBLIC ${MOCAPDB_ROOT_INCLUDE})
target_link_libraries(mocapdb_model PUBLIC Eigen3::Eigen)
