"""How the Warp-based peers time a frame: on a CUDA device, the frame's launches captured once as one
CUDA graph and replayed between two CUDA events; on the CPU device, the clock around the launches.

A frame that cannot be captured (a library call that syncs with the host inside it) is timed as
its launches between the same events, and the peer says so once on stderr as a warning, which
the harness passes on.
"""

import sys
import time


class FrameTimer:
    def __init__(self, wp, device, launch_frame, name):
        self.wp, self.device, self.launch_frame, self.name = wp, device, launch_frame, name
        self.graph = None
        self.use_graph = device.is_cuda

    def invalidate(self):
        """The frame's buffers moved: capture it again before the next replay."""
        self.graph = None

    def time(self):
        """Runs one frame; its seconds, from its first launch to its last one's end on the device."""
        wp = self.wp
        if not self.device.is_cuda:
            start = time.perf_counter()
            self.launch_frame()
            wp.synchronize_device(self.device)
            return time.perf_counter() - start
        if self.use_graph and self.graph is None:
            self.launch_frame()  # loads the modules before the capture
            try:
                with wp.ScopedCapture(device=self.device) as capture:
                    self.launch_frame()
                self.graph = capture.graph
            except Exception as e:
                print(
                    f"{self.name} peer: warning: the frame cannot be captured as a CUDA graph "
                    f"({type(e).__name__}: {e}); its launches are timed instead",
                    file=sys.stderr,
                )
                self.use_graph = False
        stream = self.device.stream
        begin = wp.Event(self.device, enable_timing=True)
        end = wp.Event(self.device, enable_timing=True)
        stream.record_event(begin)
        if self.graph is not None:
            wp.capture_launch(self.graph, stream=stream)
        else:
            self.launch_frame()
        stream.record_event(end)
        return 1e-3 * wp.get_event_elapsed_time(begin, end)


def select_device(wp, peer, name):
    """Warp's device `name`, made the current one; where it is not here, exits with one line naming `peer`."""
    if name.startswith("cuda") and not wp.is_cuda_available():
        sys.exit(f"{peer} peer: Warp finds no CUDA device")
    if name == "cpu" and not wp.is_cpu_available():
        sys.exit(f"{peer} peer: this Warp has no CPU backend (warp-clang)")
    try:
        device = wp.get_device(name)
    except Exception as e:
        sys.exit(f"{peer} peer: no Warp device {name}: {e}")
    wp.set_device(device)
    return device
