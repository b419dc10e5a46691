"""Recorder throughput and CPU: messages per second on one core, and its CPU at the rig's rates.

1. Writer path alone (in this process): BagWriter.write of one serialized TopsideFrame of 5
   samples (a 50 ms control period at 100 Hz) with the recorder's 1 s flush, best of 3
   (frames per second of one core, and the plant samples they carry).
2. The recorder process at the rig's default rates: a free-running x1 run of the rig with the
   recorder (20 Hz frames of 5 samples on 3 streams, 20 Hz commands and controller states,
   /clock once per frame): share of one core.
3. The recorder process in a lock-step run: messages per second it took, the plant samples
   per second the run covered, and its share of one core.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

from benchlib import (
    CpuPoller,
    check_alive,
    check_exit,
    emit,
    figure,
    log,
    next_domain,
    parser,
    run_dir,
)

SCENARIO = "paper_integrated"
DT = 0.01  # s, plant sample period
FRAME = 5  # samples per frame (a 50 ms control period)
LOCKSTEP_DURATION = 100.0  # s sim


def writer_throughput(n: int = 100_000) -> tuple[float, int]:
    """Frames per second BagWriter.write takes (best of 3) and the frame's size [bytes]."""
    from mpd_common.ros.frames import make_frame
    from mpd_interfaces.msg import TopsideFrame
    from mpd_rig.bags.bagio import BagWriter
    from rclpy.serialization import serialize_message

    steps = range(1000, 1000 + FRAME)
    data = serialize_message(make_frame(
        TopsideFrame, dt=DT, step=steps, t=[DT * k for k in steps], p_pump=[91.5] * FRAME,
        p_choke=[72.48] * FRAME, q_pump=[0.01] * FRAME, q_choke=[0.01] * FRAME,
        q_back=[0.0] * FRAME, z_c=[0.5] * FRAME, u_c_held=[0.5] * FRAME,
        telemetry_count=[10] * FRAME))
    best = 0.0
    for _ in range(3):
        with tempfile.TemporaryDirectory() as tmp:
            w = BagWriter(Path(tmp) / "bag")
            w.add_topic("/mpd/topside", "mpd_interfaces/msg/TopsideFrame", [])
            start = time.perf_counter()
            for k in range(n):
                w.write("/mpd/topside", data, k * 50_000_000)
            w.close()
            best = max(best, n / (time.perf_counter() - start))
    return best, len(data)


def recorded_run(mode: str, duration: float) -> tuple[float, float, int, float]:
    """Of one rig run: recorder core share, messages recorded per wall s, messages recorded,
    wall of the run window [s]."""
    import yaml
    from mpd_rig.processes.launcher import RigProcesses

    params = {"plant": {"time_mode": mode, "time_scale": 1.0, "duration": duration}}
    wd = run_dir(f"recorder_{mode}")
    rig = RigProcesses(wd, next_domain(), scenario=SCENARIO, params=params,
                       wait_for=("estimator", "controller", "recorder"))
    with rig:
        rig.start_node("estimator")
        rig.start_node("controller")
        rig.start_recorder("bag")
        rig.start_node("plant")
        names = ("estimator", "controller", "plant", "recorder")
        poller = CpuPoller(rig, names)
        check_exit(rig, "plant", poller.wait("plant", 3 * duration + 180.0))
        check_alive(rig, ("recorder",))
        rig.stop("recorder")
    shares, wall = poller.shares()
    meta = yaml.safe_load((wd / "bag" / "metadata.yaml").read_text())
    count = meta["rosbag2_bagfile_information"]["message_count"]
    return shares["recorder"], count / wall if wall else float("nan"), count, wall


def measure() -> dict:
    figs: dict = {}
    log("recorder: writer throughput ...")
    frames, size = writer_throughput()
    figure(figs, "recorder.writer_msgs_per_s", frames, "msg/s",
           f"BagWriter.write of TopsideFrame messages of {FRAME} samples ({size} bytes), 1 s "
           f"flushes, best of 3: the recorder's ceiling on one core ({FRAME * frames:.0f} "
           "top-side samples/s)")
    log("recorder: free-running x1 run ...")
    share, rate, count, wall = recorded_run("free", 20.0)
    figure(figs, "recorder.cpu_free_x1", 100 * share, "% core",
           f"recorder process at the rig's default rates ({rate:.0f} msg/s; {count} messages "
           f"in {wall:.1f} s)")
    log("recorder: lock-step run ...")
    share, rate, count, wall = recorded_run("lockstep", LOCKSTEP_DURATION)
    figure(figs, "recorder.lockstep_msgs_per_s", rate, "msg/s",
           f"messages recorded per wall second in a lock-step run ({count} in {wall:.1f} s; "
           f"the run covered {(round(LOCKSTEP_DURATION / DT) + 1) / wall:.0f} plant samples/s)")
    figure(figs, "recorder.cpu_lockstep", 100 * share, "% core",
           "recorder process during that lock-step run")
    return figs


def main() -> int:
    p = parser(__doc__.splitlines()[0])
    args = p.parse_args()
    emit(measure(), args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
