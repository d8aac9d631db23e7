#pragma once
// What the program is doing, in a few words ("reading mesh.inp", "detecting frame 3 of 100"), for an
// error that cannot say it itself: out of memory names no file and no frame. The record is a fixed
// buffer, set and read without allocating, so that reporting it cannot run out of memory too. One
// thread sets it (the one that drives the frames); any thread may read it.
namespace collide {

/// Replaces the record, printf-style; a long text is cut to the buffer.
[[gnu::format(printf, 1, 2)]] void set_stage(const char* format, ...);
/// The record: "" before the first set_stage.
const char* current_stage();

}  // namespace collide
