"""Simulated runs and the paper-shaped dataset (paper section 5) from the MuJoCo lab."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lostmetric.errors import InputError, is_finite_real
from lostmetric.progress import progress_bar
from lostmetric.signatures import STORED_CAMERA_TYPES, SignatureConfig, camera_signatures
from lostmetric.sources.run import Dataset, Run
from lostmetric.sources.sim.camera import CubeCamera, Equirectangular, MirrorModel, faces_needed
from lostmetric.sources.sim.faults import FaultConfig, FaultInjector
from lostmetric.sources.sim.mjcf import TIMESTEP, scene_mjcf
from lostmetric.sources.sim.robot import (
    SONAR_INSET,
    OdometryNoise,
    RobotParams,
    SonarWander,
    integrate_odometry,
)
from lostmetric.sources.sim.scene import Scene, load_scene

PROJECTIONS = ("annulus", "equirect")
LIGHTING = ("constant", "variable")
DEFAULT_TEST_MINUTES = 18.75
"""Test wander length: 5625 frames at 5 Hz, about 5,000 after the default 11 % drops."""


@dataclass(frozen=True)
class SimConfig:
    """Everything about a simulated run except the scene, start and seed.

    Parameters
    ----------
    frame_rate : float
        Camera frames per second (the paper's 5 Hz).
    control_rate : float
        Wander controller updates per second; a multiple of ``frame_rate``.
    face_size : int
        Cube face render size in pixels.
    projection : {"annulus", "equirect"}
        Catadioptric annulus image (`MirrorModel`) or equirectangular panorama.
    mirror : MirrorModel
    panorama : Equirectangular
    faults : FaultConfig
    odometry : OdometryNoise
    robot : RobotParams
    lighting : {"constant", "variable"}
        Constant lighting (the paper) or lights that drift by up to ``lighting_amplitude``
        (relative) over ``lighting_period`` seconds plus a seeded random flicker.
    lighting_amplitude, lighting_period : float
    signature_chunk : int
        Frames collected before their signatures are computed.
    hue_mean : {"arithmetic", "circular"}
        How the ``hue`` signature averages a sector (arithmetic: the paper's Figure 7);
        ``hue-circular`` is stored as well.
    """

    frame_rate: float = 5.0
    control_rate: float = 10.0
    face_size: int = 128
    projection: str = "annulus"
    mirror: MirrorModel = field(default_factory=MirrorModel)
    panorama: Equirectangular = field(default_factory=Equirectangular)
    faults: FaultConfig = field(default_factory=FaultConfig)
    odometry: OdometryNoise = field(default_factory=OdometryNoise)
    robot: RobotParams = field(default_factory=RobotParams)
    lighting: str = "constant"
    lighting_amplitude: float = 0.3
    lighting_period: float = 600.0
    signature_chunk: int = 64
    hue_mean: str = "arithmetic"

    def __post_init__(self) -> None:
        if self.projection not in PROJECTIONS:
            raise InputError(f"projection must be one of {PROJECTIONS}, got {self.projection!r}")
        if self.lighting not in LIGHTING:
            raise InputError(f"lighting must be one of {LIGHTING}, got {self.lighting!r}")
        if not self.frame_rate > 0:
            raise InputError(f"frame rate must be positive, got {self.frame_rate}")
        ratio = self.control_rate / self.frame_rate
        steps = 1.0 / (self.control_rate * TIMESTEP)
        if abs(ratio - round(ratio)) > 1e-9 or ratio < 1 or abs(steps - round(steps)) > 1e-9:
            raise InputError(
                f"control rate {self.control_rate} Hz must be a multiple of the frame rate and "
                f"divide the physics rate {1 / TIMESTEP:g} Hz"
            )

    @property
    def image(self) -> MirrorModel | Equirectangular:
        """The output image model in use."""
        return self.mirror if self.projection == "annulus" else self.panorama

    def signature_config(self, sectors: int = 128):
        """The `SignatureConfig` matching the image: the mirror's ring or the panorama's rows.

        The annulus uses the paper's radii 90..130 px about the mirror centre; the panorama uses
        the rows of the same elevations.
        """
        radii = (90.0, 130.0)
        if self.projection == "annulus":
            return SignatureConfig(
                centre=self.mirror.centre, radii=radii, sectors=sectors, hue_mean=self.hue_mean
            )
        e_lo, e_hi = np.degrees(self.mirror.elevation(np.array(radii)))
        p = self.panorama
        rows = (p.e_max - np.array([e_hi, e_lo])) / (p.e_max - p.e_min) * p.height
        r0, r1 = (
            int(np.clip(np.floor(rows[0]), 0, p.height - 1)),
            int(np.clip(np.ceil(rows[1]), 1, p.height)),
        )
        return SignatureConfig(panorama_rows=(r0, r1), sectors=sectors, hue_mean=self.hue_mean)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable parameters (stored in each run's ``source``)."""
        out = asdict(self)
        out["image"] = out.pop("mirror") if self.projection == "annulus" else out.pop("panorama")
        out.pop("panorama", None)
        out.pop("mirror", None)
        return out


@dataclass
class RunRecord:
    """What one simulated wander produced (before odometry noise is applied).

    Attributes
    ----------
    t : ndarray (n,)
        Times of the kept (not dropped) frames, seconds since the simulator started.
    truth : ndarray (n, 3)
        True poses at those frames: x, y (metres), theta (radians, in (-pi, pi]).
    frame_ticks : ndarray (n,)
        Control tick of each kept frame (counted from the start of this record).
    encoders : ndarray (ticks + 1, 2)
        Wheel joint angles (radians) at every control tick.
    all_truth : ndarray (frames, 3)
        True poses at every frame, dropped or not.
    n_dropped : int
    """

    t: np.ndarray
    truth: np.ndarray
    frame_ticks: np.ndarray
    encoders: np.ndarray
    all_truth: np.ndarray
    n_dropped: int


_NO_SENSORS = 1 << 13  # mjDSBL_SENSOR (8192)


def _yaw(quat: np.ndarray) -> float:
    w, x, y, z = quat
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


class LabSimulator:
    """One robot in one scene: physics, wander, encoders and (optionally) the camera.

    Parameters
    ----------
    scene : str, path or Scene
    start : tuple of float
        Start pose x, y (metres), heading (radians).
    seed : int
        Run seed (wander choices, faults, odometry noise, light flicker).
    config : SimConfig, optional
    render : bool
        Make the camera; without it only poses and encoders are produced.
    """

    def __init__(
        self,
        scene: str | os.PathLike | Scene,
        start: tuple[float, float, float],
        seed: int = 0,
        config: SimConfig | None = None,
        render: bool = True,
    ):
        import mujoco

        self.scene = load_scene(scene)
        self.start = (float(start[0]), float(start[1]), float(start[2]))
        self.seed = int(seed)
        self.config = config or SimConfig()
        cfg = self.config
        faces = ["front", "left", "back", "right"]
        if render:
            faces = faces_needed(cfg.image.e_min, cfg.image.e_max)
        self.xml = scene_mjcf(self.scene, self.start, cfg.robot, faces, cfg.face_size)
        self.model = mujoco.MjModel.from_xml_string(self.xml)
        self.data = mujoco.MjData(self.model)
        mujoco.mj_forward(self.model, self.data)
        self._mujoco = mujoco
        self.camera = CubeCamera(self.model, cfg.image, cfg.face_size) if render else None
        self.wander = SonarWander(cfg.robot, seed=self.seed)
        self.faults = FaultInjector(cfg.faults, run_seed=self.seed)
        self._light_rng = np.random.default_rng([self.seed, 21])
        self._base_light = self.model.light_diffuse.copy()
        self._n_sonar = len(cfg.robot.sonar_angles)
        self._steps = round(1.0 / (cfg.control_rate * TIMESTEP))
        self._per_frame = round(cfg.control_rate / cfg.frame_rate)
        self._flicker = 0.0
        self._last_enc = self.encoders()
        self._frames_done = 0

    def close(self) -> None:
        """Release the renderer."""
        if self.camera is not None:
            self.camera.close()
            self.camera = None

    def __enter__(self) -> LabSimulator:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def pose(self) -> np.ndarray:
        """True pose x, y (metres), theta (radians) of the wheel-axle centre."""
        q = self.data.qpos
        return np.array([q[0], q[1], _yaw(q[3:7])])

    def encoders(self) -> np.ndarray:
        """Wheel joint angles (left, right) in radians from the jointpos sensors."""
        return self.data.sensordata[:2].copy()

    def sonar(self) -> np.ndarray:
        """Sonar ranges in metres from the body edge; misses read as the sonar range."""
        raw = self.data.sensordata[2 : 2 + self._n_sonar]
        r = np.maximum(raw - SONAR_INSET, 0.0)
        r[raw < 0] = self.config.robot.sonar_range  # a miss reads -1
        return r

    def _set_light(self, t: float) -> None:
        cfg = self.config
        if cfg.lighting != "variable":
            return
        self._flicker = 0.9 * self._flicker + 0.1 * self._light_rng.normal(0.0, 0.15)
        f = (
            1.0
            + cfg.lighting_amplitude * math.sin(2 * math.pi * t / cfg.lighting_period)
            + self._flicker
        )
        self.model.light_diffuse[:] = self._base_light * max(f, 0.05)

    def run(
        self,
        n_frames: int,
        on_frame: Callable[[int, np.ndarray], None] | None = None,
    ) -> RunRecord:
        """Wander for ``n_frames`` frame periods, rendering and faulting the kept frames.

        Parameters
        ----------
        n_frames : int
            Number of frame periods (kept plus dropped frames).
        on_frame : callable, optional
            Called as ``on_frame(kept_index, frame)`` with each kept, faulted uint8 frame (the
            array is reused: copy it to keep it).

        Returns
        -------
        RunRecord
        """
        mj, m, d = self._mujoco, self.model, self.data
        cfg = self.config
        dt_c = 1.0 / cfg.control_rate
        ticks = n_frames * self._per_frame
        enc = np.empty((ticks + 1, 2))
        enc[0] = self.encoders()
        all_truth = np.empty((n_frames, 3))
        kept_t, kept_tick = [], []
        frame = None
        if self.camera is not None:
            img = cfg.image
            frame = np.zeros((img.height, img.width, 3), dtype=np.uint8)
        tick = 0
        for i in range(n_frames):
            t = (self._frames_done + i) / cfg.frame_rate
            all_truth[i] = self.pose()
            drop = self.faults.dropped()
            if not drop:
                kept_t.append(t)
                kept_tick.append(tick)
                if self.camera is not None and frame is not None:
                    self._set_light(t)
                    self.camera.render(d, out=frame)
                    self.faults.apply(frame)
                    if on_frame is not None:
                        on_frame(len(kept_t) - 1, frame)
            for _ in range(self._per_frame):
                speed = (enc[tick] - self._last_enc) / dt_c
                self._last_enc = enc[tick].copy()
                d.ctrl[:] = self.wander.command(self.sonar(), speed, dt_c)
                # Sensors are read once per control tick, not at every physics step.
                m.opt.disableflags |= _NO_SENSORS
                mj.mj_step(m, d, nstep=self._steps)
                m.opt.disableflags &= ~_NO_SENSORS
                mj.mj_kinematics(m, d)
                mj.mj_sensorPos(m, d)
                tick += 1
                enc[tick] = self.encoders()
            mj.mj_camlight(m, d)
        self._frames_done += n_frames
        idx = np.array(kept_tick, dtype=np.int64)
        truth = all_truth[idx // self._per_frame]
        return RunRecord(
            t=np.array(kept_t, dtype=np.float64),
            truth=truth,
            frame_ticks=idx,
            encoders=enc,
            all_truth=all_truth,
            n_dropped=n_frames - len(kept_t),
        )

    def odometry(self, record: RunRecord) -> np.ndarray:
        """Odometry poses (n, 3) at the kept frames, from the encoders with this run's noise."""
        noise = self.config.odometry
        noise = OdometryNoise(
            noise.encoder_sigma,
            noise.radius_error,
            noise.base_error,
            noise.ticks_per_rev,
            int(np.random.SeedSequence([noise.seed, self.seed]).generate_state(1)[0]),
        )
        odom = integrate_odometry(record.encoders, self.start, self.config.robot, noise)
        out = odom[record.frame_ticks]
        out[:, 2] = np.angle(np.exp(1j * out[:, 2]))
        return out


def run_seed(seed: int, index: int) -> int:
    """The seed of run ``index`` of a dataset made with ``seed``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1)[0])


def simulate_run(
    scene: str | os.PathLike | Scene,
    name: str,
    minutes: float,
    start: tuple[float, float, float],
    seed: int,
    config: SimConfig | None = None,
    save_frames: bool = False,
    progress: Callable[[int], None] | None = None,
):
    """Simulate one wander and return it as a `lostmetric.sources.run.Run` (not aligned).

    Parameters
    ----------
    scene : str, path or Scene
    name : str
        Run name.
    minutes : float
        Wander length in minutes.
    start : tuple of float
        Start pose x, y (metres), heading (radians).
    seed : int
        Run seed.
    config : SimConfig, optional
    save_frames : bool
        Keep the frames in the run (uint8, 384 x 284 x 3 each: about 330 kB a frame in memory).
    progress : callable, optional
        Called with the number of frame periods done since the last call.
    """
    cfg = config or SimConfig()
    if not minutes > 0:
        raise InputError(f"run length must be positive, got {minutes} minutes")
    n_frames = int(round(minutes * 60 * cfg.frame_rate))
    if n_frames < 2:
        raise InputError(
            f"a {minutes} minute run is shorter than two frames at {cfg.frame_rate} Hz"
        )
    sig_cfg = cfg.signature_config()
    img = cfg.image
    # Two chunk buffers: signatures of one are computed on a thread while the other fills.
    buffers = [
        np.empty((cfg.signature_chunk, img.height, img.width, 3), dtype=np.uint8) for _ in range(2)
    ]
    pending: list[Future] = []
    kept: list[np.ndarray] = []
    state = {"fill": 0, "buf": 0}

    def flush() -> None:
        if state["fill"]:
            chunk = buffers[state["buf"]][: state["fill"]]
            pending.append(pool.submit(camera_signatures, chunk, sig_cfg))
            state["fill"], state["buf"] = 0, 1 - state["buf"]
            if len(pending) > 1:
                pending[-2].result()  # the buffer filled next is free again

    def on_frame(_: int, frame: np.ndarray) -> None:
        buffers[state["buf"]][state["fill"]] = frame
        state["fill"] += 1
        if save_frames:
            kept.append(frame.copy())
        if state["fill"] == cfg.signature_chunk:
            flush()

    with LabSimulator(scene, start, seed, cfg) as sim, ThreadPoolExecutor(1) as pool:
        done = 0
        block = 100
        records = []
        while done < n_frames:
            step = min(block, n_frames - done)
            records.append(sim.run(step, on_frame))
            done += step
            if progress is not None:
                progress(step)
        flush()
        record = _concat(records, cfg)
        odom = sim.odometry(record)
        scene_obj = sim.scene
        parts = [f.result() for f in pending]
    sigs = {
        k: np.concatenate([p[k] for p in parts])
        if parts
        else np.zeros((0, sig_cfg.sectors), np.float32)
        for k in STORED_CAMERA_TYPES
    }
    meta = {
        "signature_params": sig_cfg.to_dict(),
        "source": {
            "kind": "mujoco-simulation",
            "scene": scene_obj.name,
            "scene_source": scene_obj.source,
            "seed": int(seed),
            "start": [float(v) for v in start],
            "frame_periods": n_frames,
            "dropped_frames": record.n_dropped,
            "config": cfg.to_dict(),
        },
    }
    frames = np.stack(kept) if save_frames and kept else None
    return Run(
        name=name,
        t=record.t,
        odom=odom,
        truth=record.truth,
        signatures=sigs,
        frames=frames,
        kind="camera",
        meta=meta,
    )


def _concat(records: list[RunRecord], cfg: SimConfig) -> RunRecord:
    """Join the records of consecutive `LabSimulator.run` calls on one simulator."""
    per = round(cfg.control_rate / cfg.frame_rate)
    t, ticks, enc, truth, allt = [], [], [records[0].encoders[:1]], [], []
    tick0 = 0
    for r in records:
        t.append(r.t)
        ticks.append(r.frame_ticks + tick0)
        enc.append(r.encoders[1:])
        truth.append(r.truth)
        allt.append(r.all_truth)
        tick0 += r.all_truth.shape[0] * per
    return RunRecord(
        t=np.concatenate(t),
        truth=np.concatenate(truth),
        frame_ticks=np.concatenate(ticks),
        encoders=np.concatenate(enc),
        all_truth=np.concatenate(allt),
        n_dropped=sum(r.n_dropped for r in records),
    )


_PARALLEL_PERIODS = 3000


def _simulate_spec(scene, spec, cfg, save_frames, queue):
    return simulate_run(scene, *spec, cfg, save_frames, None if queue is None else queue.put)


def drain(q: Any, stop: Any, advance: Callable[[int], Any]) -> None:
    """Pass the frame counts the worker processes put on ``q`` to ``advance`` until ``stop`` is
    set and ``q`` is empty. A queue whose manager died (SIGTERM to the process group) ends it
    quietly: the main thread reports the signal, and the progress bar just stops."""
    import queue as queues

    try:
        while not (stop.is_set() and q.empty()):
            try:
                advance(q.get(timeout=0.1))
            except queues.Empty:
                pass
    except (EOFError, OSError):
        return


def _simulate_parallel(scene, specs, cfg, save_frames, jobs, advance, progress):
    """Simulate the runs of ``specs`` on ``jobs`` loky processes, in order (longest first)."""
    import multiprocessing
    import threading

    from joblib import Parallel, delayed

    manager = multiprocessing.Manager() if progress else None
    q = None if manager is None else manager.Queue()
    stop = threading.Event()

    thread = (
        None if q is None else threading.Thread(target=drain, args=(q, stop, advance), daemon=True)
    )
    try:
        if thread is not None:
            thread.start()
        parallel = Parallel(n_jobs=jobs, backend="loky")
        return parallel(delayed(_simulate_spec)(scene, s, cfg, save_frames, q) for s in specs)
    finally:
        stop.set()
        if thread is not None:
            thread.join()
        if manager is not None:
            manager.shutdown()


def iter_run_specs(
    scene: Scene, seed: int, train_minutes: float, test_minutes: float, test_runs: int
) -> Iterator[tuple[str, float, tuple[float, float, float], int]]:
    """(name, minutes, start pose, run seed) of each run of a dataset, training run first.

    The training run starts at the scene's first start pose and test run k at start ``k + 1``
    (cycling), so that the test wanders begin at different places.
    """
    starts = scene.starts
    yield "train-0", train_minutes, tuple(starts[0]), run_seed(seed, 0)
    for k in range(test_runs):
        yield f"test-{k}", test_minutes, tuple(starts[(k + 1) % len(starts)]), run_seed(seed, k + 1)


def make_dataset(
    scene: str | os.PathLike | Scene = "essex-lab",
    out: str | os.PathLike = "sim-dataset",
    seed: int = 0,
    train_minutes: float = 60.0,
    test_minutes: float = DEFAULT_TEST_MINUTES,
    test_runs: int = 3,
    save_frames: bool = False,
    progress: bool = True,
    config: SimConfig | None = None,
    n_jobs: int | None = None,
) -> Path:
    """Simulate the paper's protocol and write it as a dataset directory.

    One training wander of ``train_minutes`` (60: about 16,000 frames after drops at 5 Hz) and
    ``test_runs`` test wanders of ``test_minutes`` (18.75: about 5,000 frames each) from
    different start places. Six camera signature types are computed on the fly and aligned to the
    first training signature of each type. The same arguments give the same data.

    Parameters
    ----------
    scene : str, path or Scene
        Built-in scene name (``essex-lab``, ``starmaze``, ``four-rooms``) or scene file.
    out : path-like
        Dataset directory to write (replaced atomically).
    seed : int
        Dataset seed.
    train_minutes, test_minutes : float
        Run lengths in minutes.
    test_runs : int
        Number of test wanders (0 or more).
    save_frames : bool
        Also store every kept frame as PNG (about 330 kB per frame in memory while running).
    progress : bool
        Show a rich progress bar on stderr.
    config : SimConfig, optional
        Camera, faults, odometry noise and robot settings.
    n_jobs : int, optional
        Runs simulated at once, each in its own process (joblib loky); default all cores, or 1
        for datasets under 3,000 frame periods in all. Every run is a pure function of its own
        seed, so the output is the same for any number.

    Returns
    -------
    Path
        The dataset directory.
    """
    if test_runs < 0 or int(test_runs) != test_runs:
        raise InputError(f"test runs must be a whole number >= 0, got {test_runs}")
    for what, value in (("training", train_minutes), ("test", test_minutes)):
        if not (is_finite_real(value) and value > 0):
            raise InputError(f"{what} minutes must be a positive number, got {value}")
    cfg = config or SimConfig()
    sc = load_scene(scene)
    specs = list(iter_run_specs(sc, seed, train_minutes, test_minutes, int(test_runs)))
    periods = [int(round(mins * 60 * cfg.frame_rate)) for _, mins, _, _ in specs]
    if min(periods) < 2:
        raise InputError(f"runs must last at least two frames at {cfg.frame_rate} Hz")
    total = sum(periods)
    if n_jobs is None:  # starting the processes costs seconds: not worth it for short runs
        from joblib import cpu_count

        n_jobs = cpu_count() if total >= _PARALLEL_PERIODS else 1
    jobs = min(len(specs), max(1, int(n_jobs)))
    with progress_bar(f"simulating {sc.name}", total, progress, unit="frames") as advance:
        if jobs == 1:
            runs = [simulate_run(sc, *spec, cfg, save_frames, advance) for spec in specs]
        else:
            runs = _simulate_parallel(sc, specs, cfg, save_frames, jobs, advance, progress)
    meta = {
        "scene": sc.name,
        "source": "lostmetric simulate (MuJoCo)",
        "seed": int(seed),
        "train_minutes": float(train_minutes),
        "test_minutes": float(test_minutes),
    }
    dataset = Dataset(sc.name, train=runs[:1], test=runs[1:], meta=meta).align()
    return dataset.save(out)
