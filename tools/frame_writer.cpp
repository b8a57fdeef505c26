#include "tools/frame_writer.hpp"

#include "geometry/atomic_file.hpp"
#include "geometry/obj_io.hpp"

namespace finesse {

FrameWriter::~FrameWriter()
{
    if (in_flight_.valid()) in_flight_.wait();
}

void FrameWriter::write(std::vector<Frame> frames)
{
    finish();
    in_flight_ = std::async(std::launch::async, [frames = std::move(frames)] {
        for (const Frame& frame : frames)
            write_file_atomically(frame.path, [&](std::ostream& out) { write_obj(out, frame.mesh, frame.x); });
    });
}

void FrameWriter::finish()
{
    if (in_flight_.valid()) in_flight_.get();
}

} // namespace finesse
