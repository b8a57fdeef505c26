#pragma once
// Writing a run's frames beside its next step: `finesse run` hands each
// step's frames to a FrameWriter and steps on while they are written.
#include "geometry/mesh.hpp"
#include "geometry/types.hpp"

#include <filesystem>
#include <future>
#include <vector>

namespace finesse {

/// One OBJ frame: the cloth's mesh as it was at the step (its uv may change
/// later), with the step's positions.
struct Frame {
    std::filesystem::path path;
    Mesh mesh;
    std::vector<Vec3> x;
};

/// Writes sets of frames one at a time on a thread of its own, each file
/// atomically (geometry/atomic_file.hpp), so that writing a step's frames
/// overlaps the next step. At most one set is in flight: write() first
/// waits for the set before it. A failed write is reported by the next
/// write() or by finish(), with the file's name.
class FrameWriter {
public:
    FrameWriter() = default;
    FrameWriter(const FrameWriter&) = delete;
    FrameWriter& operator=(const FrameWriter&) = delete;
    /// Waits for the set in flight; its error, if any, is dropped (the run
    /// is failing for another reason when finish() was not called).
    ~FrameWriter();

    /// Waits for the set in flight (rethrowing its error), then starts
    /// writing `frames`.
    void write(std::vector<Frame> frames);

    /// Waits for the set in flight, rethrowing its error.
    void finish();

private:
    std::future<void> in_flight_;
};

} // namespace finesse
