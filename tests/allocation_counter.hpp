#pragma once
// Counts the heap allocations of the test process, for the allocation-free tests.
// Normally the test executable interposes malloc and its relatives (glibc allows it) and
// forwards to glibc's allocator; under AddressSanitizer, which owns malloc, the
// sanitizer's allocation hook counts instead. operator new ends in malloc either way.
namespace alcal::test {

// Heap allocations made by the calling thread since the process started.
long allocations_so_far();

}  // namespace alcal::test
