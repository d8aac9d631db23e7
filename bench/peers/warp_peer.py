#!/usr/bin/env python3
"""NVIDIA Warp as a peer of the harness: the pairs of objects whose surfaces touch, each frame.

What a Warp user would build from Warp's own parts:
- broad phase: a `wp.Bvh` over the objects' world boxes, rebuilt in place each frame (LBVH on a
  CUDA device), queried with each object's box;
- narrow phase: each mesh a `wp.Mesh` (its own BVH); a candidate's smaller mesh is mapped into the
  other object's frame in double, each of its triangles queries that mesh's BVH with its box, and
  `wp.intersect_tri_tri` (Moller's test) decides the triangle pairs: float32 (the other mesh's
  points as `wp.Mesh` holds them) or float64 (the mesh file's doubles);
- on a CUDA device the frame is one CUDA graph, timed with CUDA events from the poses on the device
  to the pairs on the device; on the CPU device, by the clock around the frame's launches.

Usage: warp_peer.py --mesh FILE --poses FILE --objects N --precision float|double --out FILE
       warp_peer.py --probe --out FILE   (writes "peer warp <version> <device>", or fails with the reason)
The answer file's format: peer_files.py.
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import peer_files  # noqa: E402
import warp_frames  # noqa: E402

wp = None  # imported in main(), so that a missing Warp is one clear line


def define_kernels():
    mat34d = wp.types.matrix(shape=(3, 4), dtype=wp.float64)

    @wp.func
    def apply(p: mat34d, v: wp.vec3d):
        return wp.vec3d(
            p[0, 0] * v[0] + p[0, 1] * v[1] + p[0, 2] * v[2] + p[0, 3],
            p[1, 0] * v[0] + p[1, 1] * v[1] + p[1, 2] * v[2] + p[1, 3],
            p[2, 0] * v[0] + p[2, 1] * v[1] + p[2, 2] * v[2] + p[2, 3],
        )

    @wp.func
    def linear(p: mat34d):
        return wp.mat33d(p[0, 0], p[0, 1], p[0, 2], p[1, 0], p[1, 1], p[1, 2], p[2, 0], p[2, 1], p[2, 2])

    @wp.func
    def affine(a: wp.mat33d, t: wp.vec3d):
        return mat34d(a[0, 0], a[0, 1], a[0, 2], t[0], a[1, 0], a[1, 1], a[1, 2], t[1], a[2, 0], a[2, 1], a[2, 2], t[2])

    # float32 bounds that hold the double box: each bound moved outward by more than the rounding.
    @wp.func
    def lower_bound(lo: wp.vec3d, pad: wp.float64):
        return wp.vec3(wp.float32(lo[0] - pad), wp.float32(lo[1] - pad), wp.float32(lo[2] - pad))

    @wp.func
    def upper_bound(hi: wp.vec3d, pad: wp.float64):
        return wp.vec3(wp.float32(hi[0] + pad), wp.float32(hi[1] + pad), wp.float32(hi[2] + pad))

    @wp.func
    def padding(lo: wp.vec3d, hi: wp.vec3d):
        m = wp.max(
            wp.max(wp.max(wp.abs(lo[0]), wp.abs(lo[1])), wp.max(wp.abs(lo[2]), wp.abs(hi[0]))),
            wp.max(wp.abs(hi[1]), wp.abs(hi[2])),
        )
        return m * wp.float64(1.0e-6) + wp.float64(1.0e-30)

    @wp.func
    def to_float(v: wp.vec3d):
        return wp.vec3(wp.float32(v[0]), wp.float32(v[1]), wp.float32(v[2]))

    @wp.kernel
    def object_boxes(
        poses: wp.array(dtype=mat34d),
        object_mesh: wp.array(dtype=wp.int32),
        mesh_lo: wp.array(dtype=wp.vec3d),
        mesh_hi: wp.array(dtype=wp.vec3d),
        lowers: wp.array(dtype=wp.vec3),
        uppers: wp.array(dtype=wp.vec3),
        inverses: wp.array(dtype=mat34d),
    ):
        i = wp.tid()
        p = poses[i]
        m = object_mesh[i]
        half = wp.float64(0.5)
        c = apply(p, (mesh_lo[m] + mesh_hi[m]) * half)
        e = (mesh_hi[m] - mesh_lo[m]) * half
        r = wp.vec3d(
            wp.abs(p[0, 0]) * e[0] + wp.abs(p[0, 1]) * e[1] + wp.abs(p[0, 2]) * e[2],
            wp.abs(p[1, 0]) * e[0] + wp.abs(p[1, 1]) * e[1] + wp.abs(p[1, 2]) * e[2],
            wp.abs(p[2, 0]) * e[0] + wp.abs(p[2, 1]) * e[1] + wp.abs(p[2, 2]) * e[2],
        )
        lo = c - r
        hi = c + r
        pad = padding(lo, hi)
        lowers[i] = lower_bound(lo, pad)
        uppers[i] = upper_bound(hi, pad)
        a = wp.inverse(linear(p))
        inverses[i] = affine(a, -(a * wp.vec3d(p[0, 3], p[1, 3], p[2, 3])))

    @wp.kernel
    def candidates(
        bvh: wp.uint64,
        lowers: wp.array(dtype=wp.vec3),
        uppers: wp.array(dtype=wp.vec3),
        capacity: wp.int32,
        count: wp.array(dtype=wp.int32),
        pairs: wp.array(dtype=wp.vec2i),
    ):
        i = wp.tid()
        query = wp.bvh_query_aabb(bvh, lowers[i], uppers[i])
        j = int(0)  # noqa: UP018 (a Warp variable the loop may change)
        while wp.bvh_query_next(query, j):
            if j > i:
                k = wp.atomic_add(count, 0, 1)
                if k < capacity:
                    pairs[k] = wp.vec2i(i, j)

    def narrow_kernel(double):
        @wp.kernel
        def narrow(
            capacity: wp.int32,
            count: wp.array(dtype=wp.int32),
            pairs: wp.array(dtype=wp.vec2i),
            object_mesh: wp.array(dtype=wp.int32),
            poses: wp.array(dtype=mat34d),
            inverses: wp.array(dtype=mat34d),
            mesh_ids: wp.array(dtype=wp.uint64),
            first_triangle: wp.array(dtype=wp.int32),
            triangles: wp.array(dtype=wp.int32),
            vertices: wp.array(dtype=wp.vec3d),
            hit_count: wp.array(dtype=wp.int32),
            hits: wp.array(dtype=wp.vec2i),
        ):
            k = wp.tid()
            if k >= wp.min(count[0], capacity):
                return
            pair = pairs[k]
            # The smaller mesh's triangles query the larger mesh's tree.
            swap = triangles[object_mesh[pair[0]]] > triangles[object_mesh[pair[1]]]
            src = wp.where(swap, pair[1], pair[0])
            dst = wp.where(swap, pair[0], pair[1])
            ms = object_mesh[src]
            md = object_mesh[dst]
            inv = inverses[dst]
            pose = poses[src]
            to_dst = affine(
                linear(inv) * linear(pose),
                linear(inv) * wp.vec3d(pose[0, 3], pose[1, 3], pose[2, 3]) + wp.vec3d(inv[0, 3], inv[1, 3], inv[2, 3]),
            )
            mesh = mesh_ids[md]
            points = wp.mesh_get(mesh).points
            base_s = 3 * first_triangle[ms]
            base_d = 3 * first_triangle[md]
            hit = int(0)  # noqa: UP018 (a Warp variable the loop may change)
            for t in range(triangles[ms]):
                v0 = apply(to_dst, vertices[base_s + 3 * t])
                v1 = apply(to_dst, vertices[base_s + 3 * t + 1])
                v2 = apply(to_dst, vertices[base_s + 3 * t + 2])
                lo = wp.min(wp.min(v0, v1), v2)
                hi = wp.max(wp.max(v0, v1), v2)
                pad = padding(lo, hi)
                query = wp.mesh_query_aabb(mesh, lower_bound(lo, pad), upper_bound(hi, pad))
                f = int(0)  # noqa: UP018 (a Warp variable the loop may change)
                while wp.mesh_query_next(query, f):
                    if wp.static(double):
                        r = wp.intersect_tri_tri(
                            v0,
                            v1,
                            v2,
                            vertices[base_d + 3 * f],
                            vertices[base_d + 3 * f + 1],
                            vertices[base_d + 3 * f + 2],
                        )
                    else:
                        # wp.Mesh's indices of this peer are 3 f, 3 f + 1, 3 f + 2 (triangle soup).
                        r = wp.intersect_tri_tri(
                            to_float(v0),
                            to_float(v1),
                            to_float(v2),
                            points[3 * f],
                            points[3 * f + 1],
                            points[3 * f + 2],
                        )
                    if r != 0:
                        hit = 1
                        break
                if hit != 0:
                    break
            if hit != 0:
                h = wp.atomic_add(hit_count, 0, 1)
                hits[h] = pair

        return narrow

    return mat34d, object_boxes, candidates, {"float": narrow_kernel(False), "double": narrow_kernel(True)}


class WarpPeer:
    def __init__(self, meshes, object_mesh, poses, device, precision):
        self.device = wp.get_device(device)
        self.timer = warp_frames.FrameTimer(wp, self.device, self.launch_frame, "warp")
        self.precision = precision
        self.mat34d, self.boxes_kernel, self.candidates_kernel, narrow = define_kernels()
        self.narrow_kernel = narrow[precision]
        self.frames, self.objects = poses.shape[0], poses.shape[1]
        d = self.device
        counts = np.array([len(m) for m in meshes], dtype=np.int32)
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int32)
        soup = np.concatenate([m.reshape(-1, 3) for m in meshes])
        self.vertices = wp.array(soup, dtype=wp.vec3d, device=d)
        # One wp.Mesh a distinct mesh, its own float32 points, as a Warp user would hold it.
        self.meshes = [
            wp.Mesh(
                points=wp.array(m.reshape(-1, 3).astype(np.float32), dtype=wp.vec3, device=d),
                indices=wp.array(np.arange(3 * len(m), dtype=np.int32), dtype=wp.int32, device=d),
            )
            for m in meshes
        ]
        self.mesh_ids = wp.array(np.array([m.id for m in self.meshes], dtype=np.uint64), dtype=wp.uint64, device=d)
        self.first_triangle = wp.array(starts, dtype=wp.int32, device=d)
        self.triangles = wp.array(counts, dtype=wp.int32, device=d)
        self.mesh_lo = wp.array(np.array([m.reshape(-1, 3).min(axis=0) for m in meshes]), dtype=wp.vec3d, device=d)
        self.mesh_hi = wp.array(np.array([m.reshape(-1, 3).max(axis=0) for m in meshes]), dtype=wp.vec3d, device=d)
        self.object_mesh = wp.array(object_mesh, dtype=wp.int32, device=d)
        self.all_poses = wp.array(poses.reshape(-1, 3, 4), dtype=self.mat34d, device=d)
        self.poses = wp.zeros(self.objects, dtype=self.mat34d, device=d)
        self.inverses = wp.zeros(self.objects, dtype=self.mat34d, device=d)
        self.lowers = wp.zeros(self.objects, dtype=wp.vec3, device=d)
        self.uppers = wp.zeros(self.objects, dtype=wp.vec3, device=d)
        self.count = wp.zeros(1, dtype=wp.int32, device=d)
        self.hit_count = wp.zeros(1, dtype=wp.int32, device=d)
        self.load(0)
        wp.launch(self.boxes_kernel, dim=self.objects, inputs=self.box_inputs(), device=d)
        self.bvh = wp.Bvh(self.lowers, self.uppers)
        self.allocate(4 * self.objects + 1024)

    def box_inputs(self):
        return [self.poses, self.object_mesh, self.mesh_lo, self.mesh_hi, self.lowers, self.uppers, self.inverses]

    def allocate(self, capacity):
        self.capacity = capacity
        self.pairs = wp.zeros(capacity, dtype=wp.vec2i, device=self.device)
        self.hits = wp.zeros(capacity, dtype=wp.vec2i, device=self.device)
        self.timer.invalidate()  # the graph names the old buffers

    def load(self, frame):
        """The frame's poses into the frame's pose buffer, on the device: before the clock starts."""
        wp.copy(self.poses, self.all_poses, src_offset=frame * self.objects, count=self.objects)

    def launch_frame(self):
        d = self.device
        self.count.zero_()
        self.hit_count.zero_()
        wp.launch(self.boxes_kernel, dim=self.objects, inputs=self.box_inputs(), device=d)
        self.bvh.rebuild()
        wp.launch(
            self.candidates_kernel,
            dim=self.objects,
            inputs=[self.bvh.id, self.lowers, self.uppers, self.capacity, self.count, self.pairs],
            device=d,
        )
        wp.launch(
            self.narrow_kernel,
            dim=self.capacity,
            inputs=[
                self.capacity,
                self.count,
                self.pairs,
                self.object_mesh,
                self.poses,
                self.inverses,
                self.mesh_ids,
                self.first_triangle,
                self.triangles,
                self.vertices,
                self.hit_count,
                self.hits,
            ],
            device=d,
        )

    def detect(self, frame):
        """The frame's sorted pairs and its time; a frame whose candidates overflowed their buffer
        runs again with a larger one, and that run is the one timed."""
        self.load(frame)
        while True:
            seconds = self.timer.time()
            count = int(self.count.numpy()[0])
            if count <= self.capacity:
                break
            self.allocate(int(count * 1.25) + 1024)
        hits = int(self.hit_count.numpy()[0])
        return peer_files.canonical(self.hits[:hits].numpy() if hits else []), seconds


def main():
    global wp
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mesh")
    parser.add_argument("--poses")
    parser.add_argument("--objects", type=int)
    parser.add_argument("--precision", choices=["float", "double"], default="float")
    parser.add_argument("--device", default="cuda", help="a Warp device: cuda (the default), cuda:N or cpu")
    parser.add_argument("--timed", type=int, default=30, help="frames timed after the warm-up pass")
    parser.add_argument("--out", required=True, help="the answer file")
    parser.add_argument("--probe", action="store_true", help="only say whether Warp runs here, on which device")
    args = parser.parse_args()
    try:
        import warp

        wp = warp
        wp.init()
    except Exception as e:  # an import that fails for any reason is the same answer: no Warp here
        sys.exit(f"warp peer: Warp cannot be imported: {type(e).__name__}: {e}")
    device = warp_frames.select_device(wp, "warp", args.device)
    if args.probe:
        with open(args.out, "w") as f:
            f.write(f"peer warp {wp.config.version} {device.alias}\n")
        return
    if not (args.mesh and args.poses and args.objects):
        sys.exit("warp peer: --mesh, --poses and --objects are needed")
    try:
        blocks = peer_files.read_meshes(args.mesh)
        poses = peer_files.read_poses(args.poses, args.objects)
        meshes, object_mesh = peer_files.object_meshes(blocks, args.objects)
    except peer_files.SceneError as e:
        sys.exit(f"warp peer: {e}")
    peer = WarpPeer(meshes, object_mesh, poses, device.alias, args.precision)
    frames = [peer.detect(f)[0] for f in range(peer.frames)]
    times = [peer.detect(peer_files.pingpong(peer.frames + s, peer.frames))[1] for s in range(args.timed)]
    peer_files.write_answer(args.out, "warp", wp.config.version, device.alias, args.precision, frames, times)


if __name__ == "__main__":
    main()
