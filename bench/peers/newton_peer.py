#!/usr/bin/env python3
"""Newton (the Warp-based physics engine) as a peer of the harness: its collision pipeline's
contacts, as pairs of objects, each frame.

What a Newton user would build: a `ModelBuilder` body for each object holding its mesh as a mesh
shape (`add_shape_mesh`, margin and gap 0; the object's uniform scale as the shape's), the poses as
the state's `body_q` (float32 rigid transforms), and `CollisionPipeline` with its sweep-and-prune
(`sap`) or all-pairs (`nxn`) broad phase; or, `--shape hull`, each object's convex hull
(`add_shape_convex_hull`, Newton's GJK/MPR route). A pair is reported where Newton gives it a contact. Its
contact semantics are its own (a mesh pair is decided by distances, not triangle tests): the harness
counts its misses and extra pairs against the oracle, as for every peer.

On a CUDA device a frame's `collide` is one CUDA graph, timed with CUDA events from the poses on the
device to the contacts on the device; reading the pairs out of the contacts comes after the clock.

Usage: newton_peer.py --mesh FILE --poses FILE --objects N --broad-phase sap|nxn --out FILE
       newton_peer.py --probe --out FILE
The answer file's format: peer_files.py.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_files  # noqa: E402
import warp_frames  # noqa: E402

wp = None
newton = None


def rigid_parts(poses):
    """Each object's uniform scale (constant over the frames) and the poses without it; refuses
    poses Newton's rigid bodies cannot hold."""
    linear = poses[:, :, :, :3]
    scale = np.cbrt(np.linalg.det(linear))
    if np.any(scale <= 0):
        raise peer_files.SceneError("a pose mirrors or flattens its object: Newton's bodies are rigid")
    rotation = linear / scale[:, :, None, None]
    gram = np.einsum("fnki,fnkj->fnij", rotation, rotation)
    if np.abs(gram - np.eye(3)).max() > 1e-9:
        raise peer_files.SceneError("a pose is no rotation times a uniform scale: Newton's bodies are rigid")
    if np.abs(scale - scale[:1]).max() > 1e-12 * np.abs(scale).max():
        raise peer_files.SceneError("an object's scale changes between frames: a Newton shape's scale is fixed")
    rigid = poses.copy()
    rigid[:, :, :, :3] = rotation
    return scale[0], rigid


def define_kernels():
    mat34d = wp.types.matrix(shape=(3, 4), dtype=wp.float64)

    @wp.kernel
    def body_transforms(poses: wp.array(dtype=mat34d), body_q: wp.array(dtype=wp.transform)):
        i = wp.tid()
        p = poses[i]
        r = wp.mat33(
            wp.float32(p[0, 0]),
            wp.float32(p[0, 1]),
            wp.float32(p[0, 2]),
            wp.float32(p[1, 0]),
            wp.float32(p[1, 1]),
            wp.float32(p[1, 2]),
            wp.float32(p[2, 0]),
            wp.float32(p[2, 1]),
            wp.float32(p[2, 2]),
        )
        t = wp.vec3(wp.float32(p[0, 3]), wp.float32(p[1, 3]), wp.float32(p[2, 3]))
        body_q[i] = wp.transform(t, wp.quat_from_matrix(r))

    return mat34d, body_transforms


class NewtonPeer:
    def __init__(self, meshes, object_mesh, poses, device, broad_phase, shape="mesh"):
        self.device = wp.get_device(device)
        self.timer = warp_frames.FrameTimer(wp, self.device, self.launch_frame, "newton")
        self.frames, self.objects = poses.shape[0], poses.shape[1]
        scale, rigid = rigid_parts(poses)
        self.mat34d, self.transforms_kernel = define_kernels()
        builder = newton.ModelBuilder()
        cfg = newton.ModelBuilder.ShapeConfig(margin=0.0, gap=0.0)
        shared = [
            newton.Mesh(m.reshape(-1, 3).astype(np.float32), np.arange(3 * len(m), dtype=np.int32)) for m in meshes
        ]
        for i in range(self.objects):
            body = builder.add_body()
            s = float(scale[i])
            add = builder.add_shape_mesh if shape == "mesh" else builder.add_shape_convex_hull
            add(body, mesh=shared[object_mesh[i]], scale=(s, s, s), cfg=cfg)
        self.model = builder.finalize(device=self.device)
        self.broad_phase = broad_phase
        # Room for a few candidates, contacts and triangle pairs an object, as the scenes here have
        # (Newton's own estimate takes gigabytes at 256K objects); a frame that overflows a buffer
        # runs again with twice the room.
        self.build_pipeline(16 * self.objects + 1024, 64 * self.objects + 4096, 64 * self.objects + (1 << 20))
        self.state = self.model.state()
        self.all_poses = wp.array(rigid.reshape(-1, 3, 4), dtype=self.mat34d, device=self.device)
        self.poses = wp.zeros(self.objects, dtype=self.mat34d, device=self.device)
        self.shape_body = self.model.shape_body.numpy()

    def build_pipeline(self, pairs_max, contacts_max, triangle_pairs_max):
        self.room = (pairs_max, contacts_max, triangle_pairs_max)
        self.pipeline = newton.CollisionPipeline(
            self.model,
            broad_phase=self.broad_phase,
            shape_pairs_max=pairs_max,
            rigid_contact_max=contacts_max,
            max_triangle_pairs=triangle_pairs_max,
            include_static_kinematic_pairs=True,
            verify_buffers=False,
        )
        self.contacts = self.pipeline.contacts()
        self.timer.invalidate()  # the graph names the old pipeline's buffers

    def launch_frame(self):
        wp.launch(self.transforms_kernel, dim=self.objects, inputs=[self.poses, self.state.body_q], device=self.device)
        self.pipeline.collide(self.state, self.contacts)

    def overflowed(self):
        """The first of Newton's buffers that this frame overflowed (it drops what does not fit)."""
        narrow = self.pipeline.narrow_phase
        buffers = [
            ("candidate pair", self.pipeline.broad_phase_pair_count, self.pipeline.shape_pairs_max),
            (
                "mesh pair",
                getattr(narrow, "shape_pairs_mesh_mesh_count", None),
                getattr(narrow, "shape_pairs_mesh_mesh", None),
            ),
            ("triangle pair", getattr(narrow, "triangle_pairs_count", None), getattr(narrow, "triangle_pairs", None)),
        ]
        for what, count, room in buffers:
            if count is None or room is None:
                continue
            used = int(count.numpy()[0])
            capacity = room if isinstance(room, int) else room.shape[0]
            if used > capacity:
                return f"{used} {what}s for room for {capacity}"
        return None

    def detect(self, frame):
        wp.copy(self.poses, self.all_poses, src_offset=frame * self.objects, count=self.objects)
        while True:
            seconds = self.timer.time()
            count = int(self.contacts.rigid_contact_count.numpy()[0])
            if count < self.contacts.rigid_contact_max and not self.overflowed():
                break
            if self.room[0] > 64 * self.objects * self.objects:
                raise peer_files.SceneError(f"frame {frame}: Newton's buffers overflow at any size")
            self.build_pipeline(*(2 * r for r in self.room))
        if count == 0:
            return peer_files.canonical([]), seconds
        s0 = self.contacts.rigid_contact_shape0[:count].numpy()
        s1 = self.contacts.rigid_contact_shape1[:count].numpy()
        return peer_files.canonical(np.stack([self.shape_body[s0], self.shape_body[s1]], axis=1)), seconds


def peer_name(args):
    """The rows' name: newton-sap, newton-nxn, newton-sap-hull, ..."""
    return f"newton-{args.broad_phase}" + ("-hull" if args.shape == "hull" else "")


def main():
    global wp, newton
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh")
    parser.add_argument("--poses")
    parser.add_argument("--objects", type=int)
    parser.add_argument("--precision", choices=["float"], default="float", help="Newton's bodies are float32")
    parser.add_argument("--broad-phase", choices=["sap", "nxn"], default="sap")
    parser.add_argument(
        "--shape", choices=["mesh", "hull"], default="mesh", help="each object a mesh shape, or its convex hull's"
    )
    parser.add_argument("--device", default="cuda", help="a Warp device: cuda (the default), cuda:N or cpu")
    parser.add_argument("--timed", type=int, default=30, help="frames timed after the warm-up pass")
    parser.add_argument("--out", required=True, help="the answer file")
    parser.add_argument("--probe", action="store_true", help="only say whether Newton runs here, on which device")
    args = parser.parse_args()
    try:
        import newton as newton_module
        import warp

        wp, newton = warp, newton_module
        wp.init()
    except Exception as e:  # an import that fails for any reason is the same answer: no Newton here
        sys.exit(f"newton peer: Newton cannot be imported: {type(e).__name__}: {e}")
    device = warp_frames.select_device(wp, "newton", args.device)
    if args.probe:
        with open(args.out, "w") as f:
            f.write(f"peer {peer_name(args)} {newton.__version__} {device.alias}\n")
        return
    if not (args.mesh and args.poses and args.objects):
        sys.exit("newton peer: --mesh, --poses and --objects are needed")
    try:
        blocks = peer_files.read_meshes(args.mesh)
        poses = peer_files.read_poses(args.poses, args.objects)
        meshes, object_mesh = peer_files.object_meshes(blocks, args.objects)
        peer = NewtonPeer(meshes, object_mesh, poses, device.alias, args.broad_phase, args.shape)
        frames = [peer.detect(f)[0] for f in range(peer.frames)]
        times = [peer.detect(peer_files.pingpong(peer.frames + s, peer.frames))[1] for s in range(args.timed)]
    except peer_files.SceneError as e:
        sys.exit(f"newton peer: {e}")
    peer_files.write_answer(args.out, peer_name(args), newton.__version__, device.alias, args.precision, frames, times)


if __name__ == "__main__":
    main()
