// `asyncrl bench checkpoint --checkpoint FILE`: the checkpoint rewritten with each codec,
// level and thread count: size on disk, compression time, whole write time (compression,
// write, fsync, rename) and read time (read, CRC, decompression), as a markdown table.
#pragma once

#include <ostream>
#include <string>

namespace asyncrl::io {

// out_dir: where the rewritten checkpoints go (created; each removed after it is read
// back); empty: a folder beside the checkpoint.
void RunCheckpointCompressionBenchmark(std::ostream& out, const std::string& checkpoint_path,
                                       const std::string& out_dir);

}  // namespace asyncrl::io
