# The crafted HDF5 files through the CLI: one located line and exit 2, not a crash, a bad_alloc
# or an "internal error" (run with -DDTEACH=... -DCRAFTED=<dir of craft_hdf5>).
include(${CMAKE_CURRENT_LIST_DIR}/../common/cli.cmake)
foreach(cmd inspect recognize)
  dteach_refused("file '.*big-chunk.h5', log 'log'.*dataset 'q' is stored in chunks of 16777216 x 7"
                 ${cmd} ${CRAFTED}/big-chunk.h5)
  dteach_refused("file '.*labels-extent.h5', log 'log'.*dataset 'labels' has 68719476736 labels"
                 ${cmd} ${CRAFTED}/labels-extent.h5)
  dteach_refused("file '.*labels-unstored.h5', log 'log'.*declares 2097152 labels .* but stores 0 bytes"
                 ${cmd} ${CRAFTED}/labels-unstored.h5)
endforeach()
