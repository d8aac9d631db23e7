"""What the Python peers share: the scene files they read and the answer they write.

The harness writes a scene as `collide generate` does (a V-Collide mesh file and a pose file), runs
a peer on it and reads the peer's answer file back. Answer format, one record a line:

    collide-peer 1
    peer <name> <version> <device> <precision>
    frames <F>
    frame <f> <pairs>         F times, f = 0..F-1, each followed by <pairs> lines "<i> <j>", i < j, sorted
    timed <K>
    time <seconds>            K times: the timed frames, replaying the frames forth and back after frame F-1
    end

The frames are the warm-up pass, the peer's answer that the harness checks against the oracle.
"""

import struct

import numpy as np

POSE_MAGIC = b"CLDPOSE1"


class SceneError(Exception):
    """A scene file that cannot be read: one line naming the file and what was wrong."""


def read_meshes(path):
    """The V-Collide mesh file's blocks (a triangle count T, then 9 T numbers) as (T, 3, 3) arrays."""
    try:
        with open(path) as f:
            words = f.read().split()
        numbers = np.array(words, dtype=np.float64)
    except (OSError, ValueError) as e:
        raise SceneError(f"{path}: {e}") from e
    blocks, at = [], 0
    while at < len(numbers):
        count = numbers[at]
        if count != int(count) or count <= 0:
            raise SceneError(f"{path}: number {at + 1}: expected a triangle count, got {count}")
        count = int(count)
        end = at + 1 + 9 * count
        if end > len(numbers):
            raise SceneError(f"{path}: a block of {count} triangles ends past the file's {len(numbers)} numbers")
        blocks.append(numbers[at + 1 : end].reshape(count, 3, 3))
        at = end
    if not blocks:
        raise SceneError(f"{path}: no mesh block")
    return blocks


def read_poses(path, objects):
    """The poses as a (frames, objects, 3, 4) float64 array: the binary pose file, or V-Collide's
    text transform file (16 numbers a pose, row-major 4x4 applied to column vectors)."""
    try:
        with open(path, "rb") as f:
            data = f.read()
    except OSError as e:
        raise SceneError(f"{path}: {e}") from e
    if data[:8] == POSE_MAGIC:
        if len(data) < 32:
            raise SceneError(f"{path}: a pose file's header is 32 bytes, the file has {len(data)}")
        count, frames, doubles, _ = struct.unpack("<QQII", data[8:32])
        if count != objects or doubles != 12:
            raise SceneError(f"{path}: header says {count} objects of {doubles} doubles, expected {objects} of 12")
        if len(data) != 32 + 96 * count * frames:
            raise SceneError(f"{path}: {frames} frames of {count} poses need {32 + 96 * count * frames} bytes")
        return np.frombuffer(data, dtype="<f8", offset=32).reshape(frames, objects, 3, 4).copy()
    try:
        numbers = np.array(data.split(), dtype=np.float64)
    except ValueError as e:
        raise SceneError(f"{path}: {e}") from e
    if len(numbers) == 0 or len(numbers) % (16 * objects):
        raise SceneError(f"{path}: {len(numbers)} numbers are no whole frames of {objects} poses of 16")
    return numbers.reshape(-1, objects, 4, 4)[:, :, :3, :].copy()


def object_meshes(blocks, objects):
    """The distinct meshes and each object's mesh: one block is every object's; otherwise one block
    an object, identical blocks sharing one mesh."""
    if len(blocks) == 1:
        return blocks, np.zeros(objects, dtype=np.int32)
    if len(blocks) != objects:
        raise SceneError(f"the mesh file has {len(blocks)} blocks: expected 1 or one an object ({objects})")
    distinct, index, of_object = [], {}, np.empty(objects, dtype=np.int32)
    for i, block in enumerate(blocks):
        key = block.tobytes()
        if key not in index:
            index[key] = len(distinct)
            distinct.append(block)
        of_object[i] = index[key]
    return distinct, of_object


def pingpong(step, frames):
    """The frame a timed step replays: forth and back, as the harness replays its own cases."""
    if frames <= 1:
        return 0
    period = 2 * (frames - 1)
    p = step % period
    return p if p < frames else period - p


def write_answer(path, name, version, device, precision, frames, times):
    """frames: one (P, 2) int array of sorted pairs a frame; times: seconds of each timed frame."""
    lines = ["collide-peer 1", f"peer {name} {version} {device} {precision}", f"frames {len(frames)}"]
    for f, pairs in enumerate(frames):
        lines.append(f"frame {f} {len(pairs)}")
        lines.extend(f"{i} {j}" for i, j in pairs)
    lines.append(f"timed {len(times)}")
    lines.extend(f"time {t:.9e}" for t in times)
    lines.append("end")
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def canonical(pairs):
    """Pairs as (min, max), each once, sorted."""
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    pairs = np.sort(pairs, axis=1)
    if len(pairs) == 0:
        return pairs
    return np.unique(pairs, axis=0)
