add_subdirectory(dyntraj)
