"""The course measures (docs/course.md): progress toward the goal, displacement, turn rate and heading
error over any window of a run, from a track sampled every stats window; flocke's, not the paper's."""

from __future__ import annotations

import math

import numpy as np


class CourseTrack:
    """Course measures of any window of a run: progress toward the goal, displacement, turn, heading error.

    Sampled at the end of every ``every`` steps (the stats window) and held at the current step:
    the trunk's position, its heading unwrapped (so turns accumulate: two full circles are 4π),
    and the distance made good toward the goal (the beacon's distance at the start minus its
    distance now; without a goal, the distance walked along the initial heading, +x). Over a
    window of T seconds (docs/course.md):

    - progress (velocity made good): distance made good ÷ T (m/s); circling, turning round or
      walking sideways score 0 or less however fast the legs move;
    - displacement: straight-line distance between the window's first and last position ÷ T (m/s);
    - turn rate: net change of heading ÷ T (rad/s, + left);
    - heading error: mean |bearing of the goal| (rad; without a goal, of the initial heading).
    """

    def __init__(self, every: int, dt: float):
        """Args:
        every: steps between samples (the stats window).
        dt: control period (s).
        """
        self.every, self.dt = int(every), float(dt)
        self.x: list[float] = []
        self.y: list[float] = []
        self.heading: list[float] = []
        self.made_good: list[float] = []
        self.heading_error: list[float] = []  # mean |bearing| per complete window
        self.steps = 0
        self._now = (0.0, 0.0, 0.0, 0.0)  # x, y, unwrapped heading, made good at the current step
        self._raw = 0.0  # the last heading as the environment reports it (wrapped)
        self._d0 = 0.0  # the goal's distance at the start
        self._err_sum = 0.0
        self._err_n = 0

    def start(self, info: dict) -> None:
        """The first sample: the life's start (the ``info`` of the reset)."""
        self._raw = float(info["heading"])
        self._d0 = float(info.get("goal_distance", 0.0))
        self._now = (float(info["x"]), float(info["y"]), self._raw, self._made_good(info))
        self._sample()

    def _made_good(self, info: dict) -> float:
        d = info.get("goal_distance")
        return float(info["x"]) if d is None else self._d0 - float(d)

    def _sample(self) -> None:
        x, y, h, g = self._now
        self.x.append(x)
        self.y.append(y)
        self.heading.append(h)
        self.made_good.append(g)

    def update(self, info: dict) -> None:
        """Adds one environment step (its ``info`` dict)."""
        raw = float(info["heading"])
        d = raw - self._raw
        if d > math.pi:
            d -= 2.0 * math.pi
        elif d < -math.pi:
            d += 2.0 * math.pi
        self._raw = raw
        b = info.get("goal_bearing")
        if b is None:
            b = -raw
            b = math.atan2(math.sin(b), math.cos(b))
        self._err_sum += abs(b)
        self._err_n += 1
        self._now = (float(info["x"]), float(info["y"]), self._now[2] + d, self._made_good(info))
        self.steps += 1
        if self.steps % self.every == 0:
            self._sample()
            self.heading_error.append(self._err_sum / self._err_n)
            self._err_sum, self._err_n = 0.0, 0

    def window(self, start: int, stop: int) -> dict | None:
        """The course measures over steps [start, stop), both multiples of ``every`` within the run (else None)."""
        e = self.every
        if start < 0 or stop <= start or start % e or stop % e or stop // e >= len(self.x):
            return None
        return _course(self.x, self.y, self.heading, self.made_good, self.heading_error, start // e, stop // e,
                       (stop - start) * self.dt)  # fmt: skip

    def whole(self) -> dict | None:
        """The course measures from the start to the current step (None before the first step)."""
        if self.steps == 0:
            return None
        x, y, h, g = self._now
        errs = self.heading_error + ([self._err_sum / self._err_n] if self._err_n else [])
        weights = [self.every] * len(self.heading_error) + ([self._err_n] if self._err_n else [])
        out = _course([self.x[0], x], [self.y[0], y], [self.heading[0], h], [self.made_good[0], g], [], 0, 1,
                      self.steps * self.dt)  # fmt: skip
        out["heading_error"] = round(float(np.average(errs, weights=weights)), 5) if errs else None
        return out

    def curve(self) -> dict:
        """Per complete window: progress, displacement, turn rate, heading error; and the samples (the track)."""
        n = len(self.x) - 1
        per = [_course(self.x, self.y, self.heading, self.made_good, self.heading_error, i, i + 1,
                       self.every * self.dt) for i in range(n)]  # fmt: skip
        r = lambda v: [round(float(a), 4) for a in v]  # noqa: E731
        return {
            "progress": [p["progress_mps"] for p in per],
            "displacement": [p["displacement_mps"] for p in per],
            "turn_rate": [p["turn_rate"] for p in per],
            "heading_error": [p["heading_error"] for p in per],
            "track": {"x": r(self.x), "y": r(self.y), "heading": r(self.heading), "made_good": r(self.made_good)},
        }

    def state_dict(self) -> dict:
        """Samples and running sums (for checkpoints)."""
        return {
            "x": list(self.x),
            "y": list(self.y),
            "heading": list(self.heading),
            "made_good": list(self.made_good),
            "heading_error": list(self.heading_error),
            "steps": self.steps,
            "now": list(self._now),
            "raw": self._raw,
            "d0": self._d0,
            "err": [self._err_sum, self._err_n],
        }

    def rebuild(self, start: dict, frames: list[dict], step: int) -> None:
        """The track up to ``step`` from the run's start (the ``info`` of its reset) and its log's physics frames
        (x, y, heading at every snapshot), for a checkpoint of a run that kept none (written before the course
        measures, so without a goal). Positions, headings and distances made good are the snapshots'; each
        window's heading error is the mean over its snapshots instead of over its steps.

        Raises:
            ValueError: the frames do not cover the steps up to ``step`` at one interval dividing ``every``.
        """
        snaps = [f for f in frames if 0 < int(f.get("step", -1)) <= step]
        k = int(snaps[0]["step"]) if snaps else 0
        if k <= 0 or self.every % k or [int(f["step"]) for f in snaps] != list(range(k, step + 1, k)) or step % k:
            raise ValueError("the log's physics snapshots do not cover the run up to its checkpoint evenly")
        every, dt = self.every, self.dt
        self.__init__(every // k, dt * k)
        self.start(start)
        for f in snaps:
            self.update(f)
        self.every, self.dt, self.steps = every, dt, step

    def load_state_dict(self, s: dict) -> None:
        """Restores `state_dict` output."""
        for k in ("x", "y", "heading", "made_good", "heading_error"):
            setattr(self, k, [float(v) for v in s[k]])
        self.steps = int(s["steps"])
        self._now = tuple(float(v) for v in s["now"])
        self._raw, self._d0 = float(s["raw"]), float(s["d0"])
        self._err_sum, self._err_n = float(s["err"][0]), int(s["err"][1])


def _course(x, y, heading, made_good, heading_error, a: int, b: int, seconds: float) -> dict:
    """Course measures between samples ``a`` and ``b`` spanning ``seconds`` (see `CourseTrack`)."""
    err = heading_error[a:b]
    return {
        "progress_mps": round((made_good[b] - made_good[a]) / seconds, 5),
        "displacement_mps": round(math.hypot(x[b] - x[a], y[b] - y[a]) / seconds, 5),
        "turn_rate": round((heading[b] - heading[a]) / seconds, 5),
        "heading_error": round(float(np.mean(err)), 5) if len(err) else None,
    }


def course_summary(track: CourseTrack, steps: int, onset: int | None, before: int, after: int) -> dict:
    """Summary fields of the course: the whole run, its last ``after`` steps, and progress around the first onset.

    ``progress_recovery`` = progress over the last ``after`` steps ÷ progress over the ``before``
    steps before the onset (None where a window does not fall on the track's samples).
    """
    whole = track.whole()
    last = track.window(steps - after, steps) if after else None
    out = {
        "progress_mps": whole["progress_mps"] if whole else None,
        "course": whole,
        "course_last": last,
        "progress_before": None,
        "progress_after": None,
        "progress_recovery": None,
    }
    if onset is not None:
        pre = track.window(onset - before, onset) if before else None
        post = last if steps - after >= onset else None
        p0 = pre["progress_mps"] if pre else None
        p1 = post["progress_mps"] if post else None
        out["progress_before"], out["progress_after"] = p0, p1
        if p0 is not None and p1 is not None and abs(p0) > 1e-9:
            out["progress_recovery"] = round(p1 / p0, 5)
    return out
