#pragma once
/// @file bench_roles.hpp
/// The two processes of a case: each builds its own Context and Node, as a component would.

#include "bench_types.hpp"

namespace endoscan::bench {

/// Publishes the case's images once the receiver is matched and ready, then writes a
/// SenderReport to `report_fd`. Returns the process exit code.
int run_sender(const CaseSpec& spec, SharedProgress* progress, int report_fd);

/// Records every image its callback gets until `control_fd` reaches end of file, then
/// writes a ReceiverHeader and the records to `report_fd`. Returns the process exit code.
int run_receiver(const CaseSpec& spec, SharedProgress* progress, int control_fd, int report_fd);

/// Writes all of `bytes` (retrying short writes); false on error.
bool write_all(int fd, const void* bytes, std::size_t size);

}  // namespace endoscan::bench
