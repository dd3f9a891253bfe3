"""The viser console: a Zenoh client of the engine, run inside ``teleimpedance serve``.

``launcher/console_process.py`` calls :func:`run` in a daemon thread with the bus client it
shares with the REST API. The console

* fetches the engine's model once (``info`` queryable: MJCF) and compiles a kinematic
  :class:`~web_ui.replica.Replica`; it fetches it again when the object changes, the engine
  restarts or a ``viz`` message does not fit;
* poses the replica from ``viz`` (50 Hz ``qpos``) and draws it at :data:`RENDER_HZ` with
  batched meshes (:class:`~web_ui.scene_view.SceneView`), fingertip contact arrows, the
  damaged colour, and the operator's virtual arm with cuff and vibration motors;
* at :data:`PANEL_HZ` refreshes the status line, mirrors the state into the controls and
  pushes the live plots;
* sends only ``wire/commands.py`` commands (:mod:`web_ui.controls`);
* says what happened: engine events (lift, slip, drop, damage, disturbances, rejections,
  resets, faults, EMG staleness) and its own messages become the *current* notices of
  :class:`~web_ui.notices.NoticeBoard`, shown under the status line (superseded and expired
  ones disappear, so a browser opened later sees only what is current) plus a toast.

Threads: Zenoh callbacks only store the newest message or queue an event; viser callbacks
only send commands; everything that touches the scene runs on the :meth:`Console.run` thread
(the "copy, then push inside ``atomic()``" of STYLE.md). A browser connecting or leaving
costs the engine nothing: the engine only publishes. The info thread also watches the render
thread: no frame for :data:`STALL_S` prints its stack to stderr (nothing else could say so:
a thread stuck inside ``atomic()`` holds back every message to the browsers).
"""

from __future__ import annotations

import collections
import contextlib
import sys
import threading
import time
import traceback
from typing import Any, Literal

import numpy as np
import viser
import zenoh

from web_ui.commands_out import CommandSender
from web_ui.contact_arrows import ContactArrows, per_finger
from web_ui.controls import Controls
from web_ui.hand_switch import HandSwitchWatch, info_hand
from web_ui.haptic_arm import HapticArmView
from web_ui.notices import FAULT_TTL_S, INFO_TTL_S, REJECTION_TTL_S, Notice, NoticeBoard
from web_ui.panels.scenario import object_props
from web_ui.plot_specs import extra_sizes
from web_ui.plots import PLOT_HZ, LivePlots, plots_for
from web_ui.replica import Replica, ReplicaError
from web_ui.scene_view import SceneView
from web_ui.status import engine_status
from wire.bus import BusClient
from wire.protocol import decode

#: Scene refresh rate [Hz] (viz arrives at 50 Hz).
RENDER_HZ = 30.0
#: Status, control mirroring and plots refresh rate [Hz].
PANEL_HZ = PLOT_HZ
#: Frame-cost samples kept for statistics.
COST_SAMPLES = 600
#: No scene frame finished for this long [s] is a stalled render thread: the console prints
#: where it is to stderr (a frame takes milliseconds; a rebuild for a new hand well under 1 s).
STALL_S = 10.0

_COLORS: dict[str, Literal["blue", "yellow", "red", "green"]] = {
    "ok": "green",
    "info": "blue",
    "warn": "yellow",
    "error": "red",
}


def _plot_key(specs: tuple[Any, ...]) -> tuple[Any, ...]:
    """What a set of plots shows (titles and series labels)."""
    return tuple((p.title, tuple(t.label for t in p.traces)) for p in specs)


class Console:
    """Scene, panels and plots of one viser server, fed by one bus client.

    Args:
        server: The viser server (bound by the caller; loopback by default).
        client: The bus client (state subscription included).
        notice_seconds: Longest lifetime [s] of a notice that ends by itself (None: each
            keeps its own; ``serve --notice-seconds``, :class:`~web_ui.notices.NoticeBoard`).
    """

    def __init__(
        self, server: viser.ViserServer, client: BusClient, notice_seconds: float | None = None
    ) -> None:
        self.server, self.client = server, client
        self._lock = threading.Lock()
        self._viz: tuple[float, dict[str, Any]] | None = None
        self._events: collections.deque[dict[str, Any]] = collections.deque(maxlen=256)
        self._want_info = threading.Event()
        self._want_info.set()
        self._new_info: dict[str, Any] | None = None
        self.notices = NoticeBoard(notice_seconds)
        self._notice_lock = threading.Lock()
        #: The hand the panels are built for against the engine's (render thread only).
        self.hand_switch = HandSwitchWatch()
        self.sender = CommandSender(client, self.notify)
        self.replica: Replica | None = None
        self.view: SceneView | None = None
        self.controls: Controls | None = None
        self._xml: str | None = None
        self._object: str | None = None
        self._plot_info: dict[str, Any] | None = None
        #: Elements per hand-sensor channel of the newest state (``state.hand_extra``).
        self._extra_sizes: dict[str, int] = {}
        self._camera = "overview"
        self._was_alive = False
        self._last_viz_seq: int | None = None
        self.frames = 0
        self.costs = np.zeros(COST_SAMPLES)
        self.panel_costs = np.zeros(COST_SAMPLES)
        self._n_panel = 0
        self.started = time.monotonic()
        #: Seconds without a finished scene frame that count as a stall (:data:`STALL_S`).
        self.stall_s = STALL_S
        #: Stalls of the render thread reported so far.
        self.stalls = 0
        self._frame_t = self.started  # when the last frame finished (monotonic) [s]
        self._render_ident: int | None = None
        self._stalled_at: float | None = None
        server.gui.configure_theme(
            control_width="large", show_share_button=False, brand_color=(40, 90, 160)
        )
        gui = server.gui
        self.status = gui.add_markdown("⏳ connecting to the engine…")
        self.message = gui.add_markdown("")  # the current notices
        self._subs = [
            client.session.declare_subscriber(client.keys.viz, self._on_viz),
            client.session.declare_subscriber(client.keys.events, self._on_event),
        ]
        self._controls_folder = gui.add_folder("Controls")
        with self._controls_folder:
            self._waiting = gui.add_markdown("Controls appear when the engine answers.")
        panel = gui.add_panel()
        self._plots_tab = panel.add_tab("Live plots (last 10 s)")
        with self._plots_tab:
            self.plots = LivePlots(server)
        panel.dock_right()
        panel.set_width(430)
        gui.main_panel.dock_left()
        gui.main_panel.set_width(400)
        self.arm = HapticArmView(server)
        self.arrows = ContactArrows(server, ())
        self._last_follow = time.monotonic()
        self._info_thread = threading.Thread(target=self._info_loop, name="console-info")
        self._info_thread.daemon = True
        self._stop = threading.Event()
        self._info_thread.start()

    # ------------------------------------------------------------------ bus callbacks
    def _on_viz(self, sample: zenoh.Sample) -> None:
        try:
            msg = decode(sample.payload.to_bytes())
        except ValueError:
            return
        with self._lock:
            self._viz = (time.monotonic(), msg)

    def _on_event(self, sample: zenoh.Sample) -> None:
        try:
            msg = decode(sample.payload.to_bytes())
        except ValueError:
            return
        if not isinstance(msg, dict):
            return
        self._notice_event(msg)  # before the sender counts it: a counted rejection is shown
        self.sender.on_event(msg)
        self._events.append(msg)

    def _info_loop(self) -> None:
        """Fetch the engine's info whenever asked (blocking queries stay off the render
        thread)."""
        while not self._stop.is_set():
            self._check_stall(time.monotonic())
            if not self._want_info.wait(0.2):
                continue
            if not self.client.engine_alive:
                self._stop.wait(0.2)
                continue
            try:
                info = self.client.info(timeout=1.5)
            except Exception:  # noqa: BLE001 - a closed session during shutdown
                info = None
            if info is not None and isinstance(info.get("model"), dict):
                with self._lock:
                    self._new_info = info
                self._want_info.clear()
            else:
                self._stop.wait(0.3)

    def _check_stall(self, now: float) -> None:
        """Print the render thread's stack to stderr once it has finished no frame for
        :attr:`stall_s` (a notice could not reach the browsers: a thread stuck inside
        ``server.atomic()`` holds back every message); once per stall."""
        ident = self._render_ident
        age = now - self._frame_t
        if ident is None or self._stalled_at is not None or age < self.stall_s:
            return
        self._stalled_at = self._frame_t
        self.stalls += 1
        frame = sys._current_frames().get(ident)
        stack = "".join(traceback.format_stack(frame)) if frame is not None else "(gone)\n"
        print(
            f"teleimpedance console: no scene frame for {age:.0f} s; the render thread is at:\n"
            f"{stack}",
            file=sys.stderr,
            end="",
            flush=True,
        )

    # ------------------------------------------------------------------ messages
    def notify(self, title: str, body: str, level: str = "info", key: str | None = None) -> None:
        """Post a console message as a notice (replacing one with the same `key`) and toast it
        to every browser.

        Args:
            title, body: What the notice says.
            level: ``"ok"``, ``"info"``, ``"warn"`` or ``"error"``.
            key: Supersession key; default ``"refused"`` for values refused at a control or
                commands not sent (cleared by this console's next accepted command or a
                reset), else ``"console:<title>"``.
        """
        if key is None:
            key = "refused" if title in ("Refused", "Not sent") else f"console:{title}"
        ttl = {"error": FAULT_TTL_S, "warn": REJECTION_TTL_S}.get(level, INFO_TTL_S)
        now = time.monotonic()
        self.post(Notice(key, level, title, body, now, now + ttl))

    def post(self, notice: Notice | None) -> None:
        """Show `notice` (none: nothing) on the notice board and toast it to every
        browser."""
        if notice is None:
            return
        with self._notice_lock:
            notice = self.notices.post(notice)
            self._render_notices(time.monotonic())
        self._toast(notice)

    def _notice_event(self, ev: dict[str, Any]) -> None:
        """An engine event on the notice board (any thread: the board is locked)."""
        now = time.monotonic()
        with self._notice_lock:
            ident = ev.get("id")
            if ev.get("type") == "accepted" and isinstance(ident, str):
                if ident.startswith(self.sender.prefix):
                    self.notices.accepted_locally(str(ev.get("command")))
            before = self.notices.version
            notice = self.notices.on_event(ev, now)
            if self.notices.version != before:
                self._render_notices(now)
        if notice is not None:
            self._toast(notice)

    def _render_notices(self, now: float) -> None:
        """The current notices into the markdown under the status line (lock held)."""
        text = self.notices.markdown(now)
        if text != self.message.content:
            self.message.content = text

    def _toast(self, notice: Notice) -> None:
        for c in list(self.server.get_clients().values()):
            with contextlib.suppress(Exception):
                c.add_notification(
                    notice.title,
                    notice.text,
                    auto_close_seconds=6.0,
                    color=_COLORS.get(notice.level, "blue"),
                )

    # ------------------------------------------------------------------ model
    def _apply_info(self, info: dict[str, Any]) -> None:
        """Build (or rebuild, after a hand, controller, object switch or an engine restart)
        scene, controls and plots from an ``info``; says when that follows a hand switch or
        fails to (:class:`~web_ui.hand_switch.HandSwitchWatch`)."""
        hand = info_hand(info)
        try:
            self._build(info)
        except Exception as exc:
            self.post(self.hand_switch.failed(hand, exc, time.monotonic()))
            raise
        self.post(self.hand_switch.applied(hand, time.monotonic()))

    def _build(self, info: dict[str, Any]) -> None:
        model = info["model"]
        xml = model.get("xml")
        self._object = model.get("object")
        if xml and xml != self._xml:
            try:
                replica = Replica(xml)
            except ReplicaError as exc:
                self.notify("Cannot draw the engine's model", str(exc), "error")
                return
            with self.server.atomic():
                if self.view is not None:
                    self.view.remove()
                self.view = SceneView(self.server, replica.model, camera=self._camera)
            self.replica, self._xml = replica, xml
            self._last_viz_seq = None
        if self.controls is None:
            self._waiting.remove()
            with self._controls_folder:
                self.controls = Controls(self.server, self.sender, info, self.set_camera)
        else:
            with self._controls_folder:
                self.controls.apply_info(info)  # a hand or controller switch
        if self.replica is not None and self.controls is not None:
            mass, size = object_props(self.replica.model)
            self.controls.scenario.show_object(self._object or "none", mass, size)
        self._plot_info = info
        self._set_plot_specs()

    def _set_plot_specs(self) -> None:
        """The plots from the hand and controller declarations of the last ``info`` and the
        hand-sensor channel sizes seen in the state (rebuilt only when they change)."""
        if self._plot_info is None:
            return
        specs = plots_for(self._plot_info, self._extra_sizes)
        if _plot_key(specs) != _plot_key(self.plots.specs):
            with self.server.atomic(), self._plots_tab:
                self.plots.set_specs(specs)

    def set_camera(self, name: str) -> None:
        self._camera = name
        if self.view is not None:
            self.view.set_camera_preset(name)

    # ------------------------------------------------------------------ frames
    def frame(self, panels: bool) -> None:
        """One scene frame (and, if `panels`, one status/controls/plots refresh)."""
        t0 = time.perf_counter()
        with self._lock:
            info, self._new_info = self._new_info, None
            viz = self._viz
        if info is not None:
            self._apply_info(info)
        alive = self.client.engine_alive
        if alive and not self._was_alive:
            self._want_info.set()
        self._was_alive = alive
        got = self.client.latest("state")
        state = got[1] if got else None
        now = time.monotonic()
        while self._events:
            ev = self._events.popleft()
            if ev.get("type") in ("engine_started", "scenario_loaded"):
                self._want_info.set()
            self.post(self.hand_switch.on_event(ev, now))
            self.plots.mark(ev)
            if self.controls is not None:
                self.controls.on_event(ev)
        if state is not None:
            obj = (state.get("object") or {}).get("name") or "none"
            if self._object is not None and obj != self._object and self.replica is not None:
                self._want_info.set()
            self.post(self.hand_switch.on_hand(state.get("hand"), now))
            if self.hand_switch.want_info(now):  # the panels are still another hand's
                self._want_info.set()
            sizes = extra_sizes(state)
            if sizes != self._extra_sizes:  # the hand's sensor channels: their plots
                self._extra_sizes = sizes
                self._set_plot_specs()
            self.plots.sample(state)
        self._draw(viz, state)
        self.frames += 1
        self.costs[self.frames % COST_SAMPLES] = time.perf_counter() - t0
        if panels:
            t1 = time.perf_counter()
            self._panels(alive, got)
            self._n_panel += 1
            self.panel_costs[self._n_panel % COST_SAMPLES] = time.perf_counter() - t1

    def _draw(self, viz: tuple[float, dict[str, Any]] | None, state: dict[str, Any] | None) -> None:
        rep, view = self.replica, self.view
        if rep is None or view is None or viz is None:
            return
        msg = viz[1]
        seq = msg.get("seq")
        obj = (state or {}).get("object") or {}
        if seq != self._last_viz_seq:
            self._last_viz_seq = seq
            try:
                rep.set_qpos(msg.get("qpos") or [])
            except ReplicaError:
                self._want_info.set()
                return
            xpos, xquat = rep.geom_poses()
            view.update(xpos, xquat, rep.colors(bool(obj.get("damaged"))))
            now = time.monotonic()
            view.follow(*rep.framing_balls(), now - self._last_follow)
            self._last_follow = now
            self._draw_contacts(rep, obj, now)

    def _draw_contacts(self, rep: Replica, obj: dict[str, Any], now: float) -> None:
        self.arrows.set_fingers(rep.fingers)
        show = self.controls is None or bool(self.controls.view.arrows.value)
        tips = (
            rep.fingertip_contacts(obj.get("grip_force"), obj.get("tip_forces")) if show else None
        )
        self.arrows.update(None if tips is None else per_finger(tips), now)

    def _panels(self, alive: bool, got: tuple[float, dict[str, Any]] | None) -> None:
        state = got[1] if got else None
        age = None if got is None else time.monotonic() - got[0]
        st = engine_status(alive, state, age)
        self.sender.engine_up = st.up
        with self._notice_lock:
            self._render_notices(time.monotonic())  # expired notices disappear
        if st.text != self.status.content:
            self.status.content = st.text
        if not st.up or state is None:
            return
        if self.controls is not None:
            with self._notice_lock:
                self.controls.disturb.timed = self.notices.timed(time.monotonic())
            self.controls.sync(state)
        h = state.get("haptics") or {}
        self.arm.update(
            (h.get("cuff") or {}).get("force"), (h.get("vibro") or {}).get("volts") or []
        )
        self.plots.push()

    def run(self, stop: threading.Event) -> None:
        """Render until `stop` is set (frames never catch up after a stall)."""
        period = 1.0 / RENDER_HZ
        every = max(1, round(RENDER_HZ / PANEL_HZ))
        deadline = time.perf_counter()
        k = 0
        self._render_ident, self._frame_t = threading.get_ident(), time.monotonic()
        while not stop.is_set():
            try:
                self.frame(panels=k % every == 0)
            except Exception as exc:  # noqa: BLE001 - the console must keep drawing
                self.notify("Console error", repr(exc), "error")
            k += 1
            self._frame_t = time.monotonic()
            if self._stalled_at is not None:
                gone = self._frame_t - self._stalled_at
                print(
                    f"teleimpedance console: drawing again after {gone:.1f} s without a frame",
                    file=sys.stderr,
                    flush=True,
                )
                self._stalled_at = None
            now = time.perf_counter()
            deadline = max(deadline + period, now)
            stop.wait(deadline - now)

    def stats(self) -> dict[str, float]:
        """Server-side cost per scene frame and per panel refresh [ms] (p50, p99)."""
        n = min(self.frames, COST_SAMPLES)
        m = min(self._n_panel, COST_SAMPLES)
        out = {"frames": float(self.frames)}
        if n:
            p50, p99 = np.percentile(self.costs[:n], (50, 99)) * 1e3
            out |= {"frame_p50_ms": float(p50), "frame_p99_ms": float(p99)}
        if m:
            p50, p99 = np.percentile(self.panel_costs[:m], (50, 99)) * 1e3
            out |= {"panel_p50_ms": float(p50), "panel_p99_ms": float(p99)}
        return out

    def close(self) -> None:
        self._stop.set()
        for s in self._subs:
            with contextlib.suppress(Exception):
                s.undeclare()
        self._info_thread.join(timeout=3.0)


def run(
    client: BusClient,
    host: str,
    port: int,
    stop: threading.Event,
    notice_seconds: float | None = None,
) -> None:
    """The hook of ``launcher/console_process.py``: serve the console until `stop` is set
    (`notice_seconds`: :class:`Console`)."""
    server = viser.ViserServer(host=host, port=port, verbose=False)
    console = None
    try:
        console = Console(server, client, notice_seconds)
        console.run(stop)
    finally:
        if console is not None:
            console.close()
        server.stop()
