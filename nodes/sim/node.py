"""The base of every navloop ROS 2 node: a thin adapter that feeds a pure model in stamp order.

A node's inputs and outputs are the topics the contract (``msgs_py.contract``) lists for its role, each
input produced by the node the contract names. Inputs are buffered and released in stamp order up to
the trusted watermark of the producers (``nodes.sim.flow``); the subclass's :meth:`SimNode.process` turns
them into outputs; the node then publishes its own progress. A spacecraft role is a pure model driven
by :class:`ModelNode` (``python -m nodes.roles.<role>`` runs :func:`run_model`).
Start-up handshake: a node announces itself (progress at READY_T, re-sent every 0.2 s of wall time)
once its subscriptions see their publishers and its publishers see the subscribers the launcher said
to expect; the clock driver starts when every node has announced itself.
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
import signal
import sys
import time
import traceback
from collections.abc import Sequence
from typing import Any, Protocol

from msgs_py.codec import Codec
from msgs_py.contract import DIAGNOSTICS, PROGRESS, Topic, inputs_of, outputs_of, producer_of, progress_topic
from msgs_py.records import Progress
from nodes.errors import ConfigError, UserError
from nodes.rosenv import create_node, init_rclpy
from nodes.sim.bus import LocalBus
from nodes.sim.cpu import CpuSplit, thread_time
from nodes.sim.flow import Inbox, Watermarks
from nodes.sim.qos import reliable_keep_all

READY_T = -1.0e9  # the announced watermark before the first input (model seconds)
PROGRESS_INTERVAL_S = 0.02  # wall-clock seconds between two progress records of a node, at most
# ... by DDS when every consumer of them is in the node's process (composed), the launcher aside: its
# status and watchdog (2-s period, 120-s stalls) need far fewer
WATCHED_INTERVAL_S = 0.5


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class ForeignRunError(UserError):
    """Messages of another run reached this one."""


def make_executor():
    """rclpy's EventsExecutor where available (about 20x less overhead per message here), else the
    SingleThreadedExecutor."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor()
    return EventsExecutor()


class SimNode:
    """Subclass and implement :meth:`setup` and :meth:`process`; ``role`` selects the contract's topics."""

    role = "node"

    def __init__(
        self, args: Sequence[str] | None = None, cpu: CpuSplit | None = None, bus: LocalBus | None = None
    ) -> None:
        self.cpu = cpu or CpuSplit()  # composed nodes share their process's
        self.bus = bus or LocalBus()  # composed nodes: their deliveries to one another
        self.stop_requested = False
        self.inputs: tuple[Topic, ...] = inputs_of(self.role)
        self.outputs: tuple[Topic, ...] = outputs_of(self.role)
        from rclpy.parameter import Parameter

        self.node = create_node(
            self.role, cli_args=list(args or []), parameter_overrides=[Parameter("use_sim_time", value=True)]
        )
        self.log = self.node.get_logger()
        self.name = self.node.get_fully_qualified_name()
        self.namespace = self.node.get_namespace().strip("/")
        defaults = {
            "scenario": "",
            "seed": -1,
            "expect_subscribers": [""],
            "run_id": "",
            **self.extra_parameters(),
        }
        self.param = {name: self._declare(name, default) for name, default in defaults.items()}
        self.scenario = self._load_scenario()
        self.seed = self.scenario.seed if self.param["seed"] < 0 else int(self.param["seed"])
        # messages as CDR bytes: publish(bytes), raw subscriptions
        self.codec = Codec(self.scenario.epoch.ros_stamp(), child_frame_id=self.namespace)
        qos = reliable_keep_all()
        self.publishers = {
            t.name: self.node.create_publisher(self._type(t.type), t.name, qos)
            for t in dict.fromkeys((*self.outputs, DIAGNOSTICS))
        }
        self.published = {self._full(t): 0 for t in self.publishers}
        self.progress_pub = self.node.create_publisher(
            self._type(PROGRESS.type), progress_topic(self.name), qos
        )
        self.flow_publishers = {progress_topic(self.name): self.progress_pub}
        self.inbox = Inbox({self._full(t.name): t.order for t in self.inputs})
        self.subscriptions = [s for inp in self.inputs if (s := self._subscribe(inp, qos)) is not None]
        self.watermark = READY_T
        self._progress_due = False  # a record to publish by DDS
        self._local_progress_due = False  # a record for the readers in this process
        self._progress_sent_wall = 0.0
        self._progress_interval = PROGRESS_INTERVAL_S  # by DDS (see _pace_progress)
        self.done = False
        self.setup()
        producers = self.producers()
        self.watermarks = Watermarks(producers)
        self.progress_subscriptions = [
            s
            for name in producers
            if (s := self.listen(PROGRESS.type, progress_topic(name), self._on_progress, qos)) is not None
        ]

    # ---- to implement --------------------------------------------------------------------------
    def extra_parameters(self) -> dict[str, Any]:
        return {}

    def producers(self) -> dict[str, set[str] | None]:
        """Node name -> the topics of it this node counts (None: all it lists): whose progress to follow."""
        out: dict[str, set[str] | None] = {}
        for t in self.inputs:
            full = self._full(t.name)
            out.setdefault(producer_of(full), set()).add(full)
        return out

    def setup(self) -> None:
        """Build the pure model from ``self.scenario`` (for spacecraft ``self.namespace``)."""

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        """Handle ``events`` (t, full topic, decoded record) in stamp order; every input stamped
        <= ``through`` has now been delivered (``through`` = inf once all producers are done)."""
        raise NotImplementedError

    def finish(self) -> None:
        """Called once every producer is done and every input has been processed."""

    def close(self) -> None:
        """Called on the way out, also after an interrupt or an error (release files here)."""

    # ---- helpers for subclasses ------------------------------------------------------------------
    def publish(self, topic: str, data: bytes, record: Any = None) -> None:
        """CDR ``data`` on ``topic`` (``record``: what it encodes, for the readers in this process)."""
        full, pub = self._full(topic), self.publishers[topic]
        self._send(full, pub, data, record)
        self.published[full] += 1

    def _send(self, full: str, pub: Any, data: bytes, record: Any) -> None:
        """To the readers in other processes by DDS (if any, when some are in this one), and to these."""
        local = self.bus.readers.get(full)
        if not local or pub.get_subscription_count():
            pub.publish(data)
        if local:
            self.bus.deliver(full, data, record)

    def listen(self, type_name: str, topic: str, callback: Any, qos: Any) -> Any:
        """``callback(data, record=None)`` on each message of ``topic``: by the bus if its producer is in
        this process (None returned), else a raw DDS subscription (returned)."""
        full = self._full(topic)
        if self.bus.carries(full):
            self.bus.subscribe(full, callback)
            return None
        return self.node.create_subscription(self._type(type_name), topic, callback, qos, raw=True)

    def set_watermark(self, t: float) -> None:
        """All outputs stamped <= t are published; consumers hear of it within PROGRESS_INTERVAL_S."""
        if not math.isfinite(t):
            t = self.scenario.duration_s
        if t > self.watermark:
            self.watermark = t
            self._progress_due = self._local_progress_due = True

    # ---- machinery ---------------------------------------------------------------------------------
    def _full(self, topic: str) -> str:
        return topic if topic.startswith("/") else f"/{self.namespace}/{topic}"

    @staticmethod
    def _type(type_name: str) -> type:
        import importlib

        package, _, name = type_name.split("/")
        return getattr(importlib.import_module(f"{package}.msg"), name)

    def _declare(self, name: str, default: Any) -> Any:
        """A ROS parameter's value, of its default's type (a ConfigError naming node, parameter, value)."""
        from rclpy.exceptions import InvalidParameterTypeException

        try:
            return self.node.declare_parameter(name, default).value
        except InvalidParameterTypeException as exc:
            value = exc.args[0].split("' to '", 1)[-1].split("' of type", 1)[0]
            expected = type(default).__name__ if not isinstance(default, list) else "list of str"
            raise ConfigError(f"{self.name}: parameter {name}: {value!r}: expected {expected}") from None

    def required(self, name: str, what: str) -> Any:
        """A parameter without which the node cannot run."""
        if not self.param[name]:
            raise ConfigError(f"{self.name}: parameter {name}: missing (required): {what}")
        return self.param[name]

    def _load_scenario(self):
        from nodes.scenario import load_scenario

        return load_scenario(self.required("scenario", "the path of the scenario YAML"))

    def _subscribe(self, topic: Topic, qos) -> Any:
        full, decode, codec, seconds = self._full(topic.name), topic.decode, self.codec, self.cpu.seconds

        def on_message(data: bytes, record: Any = None) -> None:
            t0 = thread_time()
            record, t = decode(codec, data) if record is None else record, codec.time_of(data)
            t1 = thread_time()
            self.watermarks.on_message(full)
            self.inbox.push(t, full, record)
            seconds["codec"] += t1 - t0
            seconds["flow"] += thread_time() - t1

        return self.listen(topic.type, topic.name, on_message, qos)

    def _on_progress(self, msg: bytes, rec: Progress | None = None) -> None:
        t0 = thread_time()
        self.watermarks.on_progress(self._checked(rec or self.codec.from_progress(msg)))
        self.cpu.seconds["flow"] += thread_time() - t0

    def _checked(self, rec: Progress) -> Progress:
        """Another run's record on our topics means two runs share a ROS domain: stop, say so. A node
        started by hand (no ``run_id``) belongs to whatever run it joins."""
        if self.param["run_id"] and rec.run != self.param["run_id"]:
            raise ForeignRunError(
                f"{self.name}: progress of {rec.node} from run {rec.run!r}, not this run {self.param['run_id']!r}: "
                f"another navloop run uses ROS_DOMAIN_ID={os.environ.get('ROS_DOMAIN_ID', '0')}; give each its own"
            )
        return rec

    def _progress(self, done: bool = False) -> Progress:
        return Progress(self.name, self.watermark, dict(self.published), done, self.param["run_id"])

    def _send_progress(self, done: bool = False) -> None:
        self._progress_due = self._local_progress_due = False
        self._progress_sent_wall = time.monotonic()
        t0 = thread_time()
        rec = self._progress(done)
        data = self.codec.progress(rec)
        self.cpu.seconds["flow"] += thread_time() - t0
        self._send(progress_topic(self.name), self.progress_pub, data, rec)

    def _flush_progress(self) -> None:
        """Progress records only steer flow control, never the data, so they are rate-limited in
        wall-clock time (at most one per PROGRESS_INTERVAL_S by DDS) without any effect on results.
        The readers in this process (composed nodes) get each one at once: a call, not a message."""
        if self._local_progress_due:
            self._local_progress_due = False
            topic = progress_topic(self.name)
            if self.bus.count(topic):
                t0 = thread_time()
                self.bus.deliver(topic, None, self._progress())
                self.cpu.seconds["flow"] += thread_time() - t0
        if self._progress_due and time.monotonic() - self._progress_sent_wall >= self._progress_interval:
            self._send_progress()

    def _pace_progress(self) -> None:
        """Once started: DDS carries this node's progress at WATCHED_INTERVAL_S when the graph's
        consumers of it are all in this process (the launcher's subscriber aside)."""
        topic = progress_topic(self.name)
        if self.bus.count(topic) and self._expected_subscribers().get(topic, 0) <= self.bus.count(topic) + 1:
            self._progress_interval = WATCHED_INTERVAL_S

    def _expected_subscribers(self) -> dict[str, int]:
        out = {}
        for item in self.param["expect_subscribers"] or ():
            if item:
                topic, _, n = item.partition("=")
                out[topic] = int(n)
        return out

    def _unmatched(self) -> list[str]:
        """What the start-up handshake still waits for (empty when ready)."""
        # its producers' progress too: a record published before this reader matched would never come,
        # and a producer's last one before it waits on us (a replay's window) is needed
        readers = [*self.subscriptions, *self.progress_subscriptions]
        missing = [f"a publisher of {s.topic_name}" for s in readers if s.get_publisher_count() == 0]
        expect = self._expected_subscribers()  # by full topic name; less those the bus serves
        for topic, pub in {**self.publishers, **self.flow_publishers}.items():
            topic = self._full(topic)
            n, want = pub.get_subscription_count(), expect.get(topic, 0) - self.bus.count(topic)
            if n < want:
                missing.append(f"{want} subscribers of {topic} in other processes (has {n})")
        return missing

    def _pump(self) -> None:
        t0 = thread_time()
        through = self.watermarks.advance()
        events = self.inbox.pop_through(through)
        self.cpu.seconds["flow"] += thread_time() - t0
        if events or through > self.watermark:
            self.process(events, through)
        if self.watermarks.all_done() and not len(self.inbox) and not self.done:
            self.finish()
            self.done = True
            self._send_progress(done=True)

    def request_stop(self, signum: int = 0, frame: Any = None) -> None:
        """SIGINT/SIGTERM once the node runs: a flag the spin loop reads between two callbacks.

        An exception raised by the signal inside a callback (rclpy's handlers, Python's default
        SIGINT) could land in the middle of the recorder's MCAP chunk write, and the writer closed
        after it left an unreadable bag: so a node stops only between callbacks, within
        PROGRESS_INTERVAL_S plus the callback in progress."""
        self.stop_requested = True

    def spin(self) -> None:
        spin_nodes([self])


def spin_nodes(nodes: Sequence[SimNode]) -> None:
    """Run ``nodes`` (one, or several composed in one process) on one executor until every one is
    done or one is asked to stop: the start-up handshake, then inputs, pumps and progress in turn."""
    executor = make_executor()
    for node in nodes:
        node.executor = executor
        executor.add_node(node.node)
    announced = 0.0
    waiting_since = time.monotonic()
    stopping = lambda: any(n.stop_requested for n in nodes)  # noqa: E731
    while not stopping() and (missing := [m for n in nodes for m in n._unmatched()]):
        executor.spin_once(timeout_sec=0.05)
        if time.monotonic() - waiting_since > 5.0:
            nodes[0].log.info(f"waiting for {'; '.join(missing)}")
            waiting_since = time.monotonic()
    for node in nodes:
        node.cpu.started()
        node._pace_progress()
    gc.freeze()  # what start-up built (modules, models' tables) lives on: the collector need not rescan it
    running = list(nodes)
    while running and not stopping():
        if time.monotonic() - announced > 0.2:
            for node in running:
                if node.watermark == READY_T:
                    node._send_progress()  # the start-up announcement, until inputs flow
            announced = time.monotonic()
        # no wait while the nodes here have delivered to one another: they have work
        executor.spin_once(timeout_sec=0.0 if nodes[0].bus.take_delivered() else PROGRESS_INTERVAL_S)
        for node in running:
            node._pump()
            node._flush_progress()
        running = [n for n in running if not n.done]
    if stopping():
        return
    from rclpy.duration import Duration

    # let the recorder have everything before we exit; note what some subscriber still lacks
    for node in nodes:
        node.unacked = [
            pub.topic_name
            for pub in [*node.publishers.values(), node.progress_pub]
            if not pub.wait_for_all_acked(Duration(seconds=10))
        ]


def _say(text: str) -> None:
    """To stderr (the node's log), if it can be written at all (not on a full disk)."""
    with contextlib.suppress(OSError):
        print(text, file=sys.stderr, flush=True)


class Model(Protocol):
    """A spacecraft role's pure model, as :class:`ModelNode` and the batch runner drive it."""

    role: str  # the contract's name of the role
    watermark: float  # every output stamped <= it has been returned

    def __init__(self, scenario: Any, spacecraft: str, seed: int) -> None: ...

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        """Handle ``events`` (t, contract topic name, record) in stamp order, every input stamped <=
        ``through`` being delivered (``through`` = inf once the producers are done); return the outputs
        as (contract topic name, record), in publication order."""
        ...


class ModelNode(SimNode):
    """The ROS node of a spacecraft role: decodes its inputs, steps its model, encodes the outputs."""

    model_class: type[Model]

    @classmethod
    def of(cls, model_class: type[Model]) -> type[ModelNode]:
        """The node class of a model's role."""
        return type(
            f"{model_class.__name__}Node", (cls,), {"role": model_class.role, "model_class": model_class}
        )

    def setup(self) -> None:
        self.model = self.model_class(self.scenario, self.namespace, self.seed)
        self._relative = {self._full(t.name): t.name for t in self.inputs}
        self._encode = {t.name: t.encode for t in (*self.outputs, DIAGNOSTICS)}

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        relative, encode, codec, seconds = self._relative, self._encode, self.codec, self.cpu.seconds
        t0 = thread_time()
        outputs = self.model.step([(t, relative[topic], r) for t, topic, r in events], through)
        t1 = thread_time()
        seconds["models"] += t1 - t0
        for name, record in outputs:
            data = encode[name](codec, record)
            seconds["codec"] += thread_time() - t1
            self.publish(name, data, record)
            t1 = thread_time()
        self.set_watermark(self.model.watermark)


def run_model(model_class: type[Model], argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m nodes.roles.<role>`` for a spacecraft role."""
    return run_node(ModelNode.of(model_class), argv)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def run_node(cls: type[SimNode], argv: Sequence[str] | None = None) -> int:
    """Entry point of ``python -m nodes.<role>``: exit 0 when done or interrupted, 1 on an error."""
    argv = list(sys.argv if argv is None else argv)
    return run_nodes([(cls, argv)], argv)


def run_nodes(
    members: Sequence[tuple[type[SimNode], Sequence[str]]],
    init_args: Sequence[str] = (),
    bus: LocalBus | None = None,
) -> int:
    """Run nodes (class, ROS arguments) in this process, on one rclpy context (one DDS participant)
    and one executor: exit 0 when every one is done or on an interrupt, 2 on a user error, 1 on another.

    SIGINT/SIGTERM interrupt the start-up at once (nothing is recorded yet) and, once the nodes run,
    stop them between two callbacks (:meth:`SimNode.request_stop`); rclpy installs no handler of its own.
    ``init_args``: the process's global ROS arguments (a single node's own; none for composed nodes);
    ``bus``: the deliveries between composed nodes (``nodes.sim.bus``).
    """
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    for signum in STOP_SIGNALS:
        signal.signal(signum, _interrupt)
    init_rclpy(args=list(init_args), signal_handler_options=SignalHandlerOptions.NO)
    cpu = CpuSplit()  # the process's: composed nodes add up their timers in it
    nodes: list[SimNode] = []
    role = members[0][0].role

    def stop(signum: int, frame: Any) -> None:
        for node in nodes:
            node.request_stop(signum, frame)

    try:
        for cls, argv in members:
            role = cls.role
            nodes.append(cls(list(argv), cpu=cpu, bus=bus))
        role = ", ".join(n.name for n in nodes) if len(nodes) > 1 else role
        for signum in STOP_SIGNALS:
            signal.signal(signum, stop)
        nodes[0].spin() if len(nodes) == 1 else spin_nodes(nodes)
        return 0
    except KeyboardInterrupt:
        return 0
    except UserError as exc:
        _say(f"{role}: {exc}")
        return 2
    except SystemExit as exc:
        _say(str(exc))
        return 2
    except Exception:
        _say(traceback.format_exc().rstrip())
        return 1
    finally:
        for node in nodes:
            node.close()
        executor = getattr(nodes[0], "executor", None) if nodes else None
        if executor is not None:  # release the nodes first: destroying one under an executor can hang
            for node in nodes:
                executor.remove_node(node.node)
            executor.shutdown()
        for node in nodes:
            node.node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        if nodes:
            cpu.write()  # the process's CPU through the DDS shutdown
