# search/: the search session (an archive opened for search: configuration, stored sequences,
# the candidate sources, exact rerank, top k, reindex) and the batch import that prepares motions
# for it. It uses engine/, storage/ and importers/, never SQLite directly nor a storage backend's
# details.
find_package(TBB REQUIRED CONFIG)  # import_batch.cc: oneTBB's parallel_pipeline
file(GLOB MOCAPDB_SEARCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(mocapdb_search ${MOCAPDB_SEARCH_SOURCES})
target_link_libraries(mocapdb_search PUBLIC mocapdb_storage mocapdb_engine mocapdb_importers
                      PRIVATE TBB::tbb)
