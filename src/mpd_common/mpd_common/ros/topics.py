"""Every topic of the rig, its type and its QoS, in one place (docs/architecture.md, "Topics
and QoS").

Names are relative, so ``--ros-args -r __ns:=/rig2`` moves a whole rig. QoS choices:

* Data streams the next node must process sample by sample (top-side, estimate and truth
  frames, telemetry): RELIABLE, KEEP_LAST with a deep queue (2000 frames, 100 s of sim time
  at the 50 ms control period), so that no sample is dropped when a consumer lags (lock-step
  relies on it; a monitor or recorder may fall far behind a fast lock-step run and catch
  up). A frame carries every plant sample of one control period. Top-side and telemetry are
  VOLATILE: the plant starts time only once its top-side writer has matched every awaited
  reader.
* The estimate and truth frames, the choke command and the controller state: RELIABLE,
  TRANSIENT_LOCAL, depth 2000 (100 s at 20 Hz): an observer (monitor, recorder) whose
  subscription the writer has not matched yet when the first ones go out still gets them on
  matching, and one that lags loses none. The loop's own readers (the plant of the command,
  the controller of the estimate and the truth) subscribe VOLATILE (:attr:`Topic.live_qos`):
  a node started again would otherwise receive up to 2000 stale frames of an earlier run.
* Status and applied changes: RELIABLE, TRANSIENT_LOCAL, so a late subscriber (a monitor, the
  recorder) gets the latest status and the recent history of changes.
* Refused changes: RELIABLE, VOLATILE, depth 100, on a topic of their own, so that a flood of
  refused events cannot evict the applied history from the transient-local queue.
* Events: the topic's profile is RELIABLE, VOLATILE, depth 100, what ``ros2 topic pub``
  offers by default, so the stock tools' events arrive. One node subscribes to it, the plant
  (twice: volatile, and transient-local for the rig's own ``mpd-event``, which publishes
  TRANSIENT_LOCAL, :attr:`Topic.latched_qos`; the second copy of an event is dropped), so a
  stock ``ros2 topic pub --once``, which publishes on its first match and leaves 0.1 s
  later, has matched the one node that takes it. The plant re-publishes every event for a
  rig node on the relayed-events topic: RELIABLE, TRANSIENT_LOCAL, depth 100, from the
  plant, which lives the whole run, so the estimator, the controller and the recorder get
  each event also when they match the plant after it was sent.
* Alarms: RELIABLE, TRANSIENT_LOCAL, depth 100 (raised and cleared on change), so a late
  subscriber sees the recent alarms.
* Diagnostics (the standard ``/diagnostics``, diagnostic_msgs): RELIABLE, VOLATILE, depth 100,
  one array per node per wall second.
* Observer progress: RELIABLE, VOLATILE, depth 10 (only the newest matters).
* /clock: RELIABLE, KEEP_LAST 10 000 (compatible with rclpy's best-effort time source).
"""

from __future__ import annotations

from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy


@dataclass(frozen=True)
class Topic:
    """A topic: name, ROS type name ("pkg/msg/Type"), QoS and meaning."""

    name: str
    type_name: str
    depth: int
    latched: bool
    doc: str

    @property
    def qos(self) -> QoSProfile:
        """The QoS profile publishers and subscribers of this topic use."""
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=self.depth,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=(DurabilityPolicy.TRANSIENT_LOCAL if self.latched
                        else DurabilityPolicy.VOLATILE))

    @property
    def latched_qos(self) -> QoSProfile:
        """The profile with history (TRANSIENT_LOCAL), for a topic whose plain profile has
        none: a publisher that hands its recent samples to late subscribers."""
        qos = self.qos
        qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
        return qos

    @property
    def live_qos(self) -> QoSProfile:
        """The profile without history, for a consumer that must see only what is sent after
        it joined (it still matches a transient-local publisher)."""
        qos = self.qos
        qos.durability = DurabilityPolicy.VOLATILE
        return qos


TOPSIDE = Topic("mpd/topside", "mpd_interfaces/msg/TopsideFrame", 2000, False,
                "fast top-side measurements: one frame per control period, every plant sample")
TELEMETRY = Topic("mpd/telemetry", "mpd_interfaces/msg/BottomholeTelemetry", 100, False,
                  "slow, delayed mud-pulse telemetry of p_bit and q_bit")
TRUTH = Topic("mpd/truth", "mpd_interfaces/msg/BottomholeTruthFrame", 2000, True,
              "the plant's true p_bit, q_bit (debug and decoupled mode), one frame per "
              "top-side frame")
ESTIMATE = Topic("mpd/estimate", "mpd_interfaces/msg/BottomholeEstimateFrame", 2000, True,
                 "p_bar_bit, q_bar_bit: one frame per top-side frame, an estimate per sample")
COMMAND = Topic("mpd/choke_command", "mpd_interfaces/msg/ChokeCommand", 2000, True,
                "choke opening command u_c, one per control instant")
CONTROLLER_STATE = Topic("mpd/controller_state", "mpd_interfaces/msg/ControllerState", 2000,
                         True, "L1 controller internals at each control instant")
RIG_STATUS = Topic("mpd/rig_status", "mpd_interfaces/msg/RigStatus", 1, True,
                   "plant time mode, sim time and achieved real-time factor (1 Hz wall)")
EVENTS = Topic("mpd/events", "mpd_interfaces/msg/ScenarioEvent", 100, False,
               "scenario events: parameter changes, optionally scheduled for a sim time")
RELAYED_EVENTS = Topic("mpd/relayed_events", "mpd_interfaces/msg/ScenarioEvent", 100, True,
                       "every event the plant took from mpd/events for a rig node, stamped "
                       "with the plant's sim time when it took it: what the estimator, the "
                       "controller and the recorder take")
APPLIED = Topic("mpd/applied_changes", "mpd_interfaces/msg/AppliedChange", 100, True,
                "every parameter change applied by any node, on any path")
REFUSED = Topic("mpd/refused_changes", "mpd_interfaces/msg/AppliedChange", 100, False,
                "every parameter change refused by any node, on any path, with the reason")
ALARMS = Topic("mpd/alarms", "mpd_interfaces/msg/Alarm", 100, True,
               "alarms raised and cleared: stale inputs, operating window, safe hold")
DIAGNOSTICS = Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", 100, False,
                    "per-node health: input ages, rejected-message counters, mode")
PROGRESS = Topic("mpd/observer_progress", "mpd_interfaces/msg/ObserverProgress", 10, False,
                 "how far the monitor and recorder have got (lock-step flow control)")
CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", 10000, False,
              "simulation time, published by the plant (the only clock source)")

#: what the recorder records (observer progress is the observers' own chatter, not the rig's;
#: the events as the plant relayed them: a subscriber to mpd/events other than the plant could
#: be the one match on which a stock ``ros2 topic pub --once`` publishes and leaves)
ALL = (TOPSIDE, TELEMETRY, TRUTH, ESTIMATE, COMMAND, CONTROLLER_STATE, RIG_STATUS,
       RELAYED_EVENTS, APPLIED, REFUSED, ALARMS, DIAGNOSTICS, CLOCK)
