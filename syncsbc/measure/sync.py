"""Synchronization metrics from per-robot belief time series and the ground-truth time t_GT.

Beliefs are step functions: ``times`` (T,) increasing, seconds, and ``values`` (N, T, M) bool, the
belief of each of N robots from ``times[k]`` until ``times[k+1]`` (before ``times[0]``: empty). For a
stable interval starting at t_GT with true class y (one-hot y*), per robot:

* t_i^b = first time b_i = y* (at any time; before t_GT it is a false positive),
* t_i^* = first time at or after t_GT that s_i = y* (a belief already held at t_GT counts at t_GT).

Delta = max_i t_i^* - min_i t_i^*. A robot that never concludes is never dropped: it is counted in
``n_robots - concluded`` and enters Delta at ``t_end`` (the end of observation), so Delta is then a
lower bound and ``delta_censored`` is True; with no robot concluded Delta is NaN. Delays are
t - t_GT (positive: late). Messages (send times and kinds, optionally bytes) are counted in total
and until convergence (the last t_i^*, or ``t_end`` when not all concluded). Pure numpy.

Beside these, :func:`authors_metrics` measures by the authors' rules (summary.json's ``sync.authors``):
t_i^* is the *latest* time robot i came to hold s_i = y* (the start of its last stretch, if it still
holds it at ``t_end``; a robot that does not is dropped, not counted), Delta is max - min over the
robots kept, and messages are counted per robot while that robot does not hold its conclusion
(summed over robots).

:func:`belief_series` turns the belief log's rows into these step functions on one shared time grid;
the ``robots_*`` forms take each robot's own step function instead (only its change times, so memory
does not grow with robots x rows), and :func:`sync_block` measures every behavior segment of a run
with them (summary.json's ``sync``; the robots' series from
:class:`syncsbc.measure.belief_steps.BeliefSteps`).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from ..core.jsonable import jsonable
from .summary import AuthorsSync, SyncBlock, SyncSegment


def series_from_changes(
    changes: Sequence[Iterable[tuple[float, Sequence[bool]]]], n_classes: int, start_s: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) from per-robot change lists [(t, belief), ...], beliefs empty until their first change."""
    changes = [list(c) for c in changes]
    times = np.array(sorted({float(start_s), *(float(t) for c in changes for t, _ in c)}))
    values = np.zeros((len(changes), len(times), n_classes), dtype=bool)
    for i, c in enumerate(changes):
        for t, b in sorted(c, key=lambda x: x[0]):
            values[i, np.searchsorted(times, t) :] = np.asarray(b, dtype=bool)
    return times, values


def first_time(times: np.ndarray, values: np.ndarray, target: np.ndarray, t_min: float = -math.inf) -> float:
    """First t >= t_min at which the step function (times, values (T, M)) equals ``target``; NaN if never."""
    times = np.asarray(times, dtype=float)
    match = np.all(np.asarray(values, dtype=bool) == np.asarray(target, dtype=bool), axis=-1)
    held = np.searchsorted(times, t_min, side="right") - 1  # sample in force at t_min
    if held >= 0 and match[held]:
        return float(t_min)
    later = np.nonzero(match & (times > t_min))[0]
    return float(times[later[0]]) if later.size else math.nan


def ever_before(times: np.ndarray, values: np.ndarray, target: np.ndarray, t_max: float) -> bool:
    """True when the step function equals ``target`` at some time strictly before ``t_max``."""
    times = np.asarray(times, dtype=float)
    match = np.all(np.asarray(values, dtype=bool) == np.asarray(target, dtype=bool), axis=-1)
    return bool(np.any(match & (times < t_max)))


@dataclass(frozen=True)
class SyncMetrics:
    """Synchronization of one stable interval. Times in seconds; NaN where undefined."""

    n_robots: int
    true_class: int
    t_gt: float
    t_end: float
    t_b: np.ndarray  #: (N,) first correct internal belief
    t_star: np.ndarray  #: (N,) first correct synchronized belief at or after t_GT
    concluded: int  #: robots with a t_i^*
    delta_s: float  #: max t* - min t*; never-concluded robots at t_end
    delta_censored: bool  #: some robot never concluded (Delta is a lower bound)
    convergence_s: float  #: last t_i^* when every robot concluded, else NaN
    formation_delay_s: np.ndarray  #: (N,) t_i^b - t_GT
    swarm_formation_delay_s: float  #: max_i t_i^b - t_GT (NaN if some robot never formed it)
    false_positives: int  #: robots whose correct internal belief formed before t_GT
    sync_false_positives: int  #: robots whose s_i was y* before t_GT
    wrong_sync: int  #: robots whose s_i named another class at or after t_GT
    messages_total: dict[str, int]
    messages_until_convergence: dict[str, int]
    bytes_total: int | None = None
    bytes_until_convergence: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (arrays as lists, NaN as None): the ``sync`` block of summary.json."""
        return jsonable(asdict(self))


def _count(kinds: Sequence[str], mask: np.ndarray) -> dict[str, int]:
    out: dict[str, int] = {}
    for kind, keep in zip(kinds, mask):
        if keep:
            out[kind] = out.get(kind, 0) + 1
    return dict(sorted(out.items()))


def sync_metrics(
    times: np.ndarray,
    b: np.ndarray,
    s: np.ndarray,
    t_gt: float,
    true_class: int,
    *,
    t_end: float | None = None,
    message_times: Sequence[float] = (),
    message_kinds: Sequence[str] = (),
    message_bytes: Sequence[int] | None = None,
) -> SyncMetrics:
    """Metrics for the interval starting at ``t_gt`` with true class ``true_class``.

    ``b``, ``s``: (N, T, M) bool over ``times`` (T,). ``t_end`` defaults to max(times[-1], t_gt).
    """
    times = np.asarray(times, dtype=float)
    b, s = np.asarray(b, dtype=bool), np.asarray(s, dtype=bool)
    if b.ndim != 3 or b.shape != s.shape or b.shape[1] != times.shape[0]:
        raise ValueError("b and s must both have shape (N, T, M) with T = len(times)")
    n, _, m = b.shape
    if not 0 <= true_class < m:
        raise ValueError(f"true_class {true_class} out of range for {m} classes")
    t_end = float(max(times[-1] if times.size else t_gt, t_gt) if t_end is None else t_end)
    return robots_sync_metrics(
        [(times, b[i], s[i]) for i in range(n)], m, t_gt, true_class, t_end=t_end, message_times=message_times,
        message_kinds=message_kinds, message_bytes=message_bytes,
    )


#: One robot's beliefs as a step function: (times (T_i,) increasing, b (T_i, M), s (T_i, M)) bool, each
#: value held from its time on, empty before the first. Any grid containing the robot's own change times
#: gives the same metrics.
RobotSeries = tuple[np.ndarray, np.ndarray, np.ndarray]


def robots_sync_metrics(
    robots: Sequence[RobotSeries],
    n_classes: int,
    t_gt: float,
    true_class: int,
    *,
    t_end: float,
    message_times: Sequence[float] = (),
    message_kinds: Sequence[str] = (),
    message_bytes: Sequence[int] | None = None,
) -> SyncMetrics:
    """:func:`sync_metrics` from each robot's own step function (``RobotSeries``, one per robot)."""
    n, m = len(robots), n_classes
    if not 0 <= true_class < m:
        raise ValueError(f"true_class {true_class} out of range for {m} classes")
    y = np.zeros(m, dtype=bool)
    y[true_class] = True

    t_b = np.array([first_time(t, b, y) for t, b, _ in robots])
    t_star = np.array([first_time(t, s, y, t_gt) for t, _, s in robots])
    done = ~np.isnan(t_star)
    concluded = int(done.sum())
    if concluded == 0:
        delta = math.nan
    else:
        censored_t = np.where(done, t_star, t_end)
        delta = float(censored_t.max() - censored_t.min())
    convergence = float(t_star.max()) if concluded == n and n > 0 else math.nan

    wrong = 0
    for times, _, s in robots:
        s = np.asarray(s, dtype=bool).reshape(len(times), m)
        named = s.any(axis=-1) & ~np.all(s == y, axis=-1)
        held_at_gt = np.searchsorted(times, t_gt, side="right") - 1
        after = times >= t_gt
        if held_at_gt >= 0:
            after[held_at_gt] = True
        wrong += bool(np.any(named & after))

    mt = np.asarray(message_times, dtype=float)
    kinds = list(message_kinds)
    if mt.shape[0] != len(kinds):
        raise ValueError("message_times and message_kinds differ in length")
    horizon = convergence if not math.isnan(convergence) else t_end
    until = mt <= horizon
    nbytes = None if message_bytes is None else np.asarray(message_bytes, dtype=np.int64)

    return SyncMetrics(
        n_robots=n,
        true_class=int(true_class),
        t_gt=float(t_gt),
        t_end=t_end,
        t_b=t_b,
        t_star=t_star,
        concluded=concluded,
        delta_s=delta,
        delta_censored=bool(0 < concluded < n),
        convergence_s=convergence,
        formation_delay_s=t_b - t_gt,
        swarm_formation_delay_s=float(np.max(t_b) - t_gt) if n and not np.isnan(t_b).any() else math.nan,
        false_positives=int(np.sum(t_b < t_gt)),
        sync_false_positives=int(sum(ever_before(t, s, y, t_gt) for t, _, s in robots)),
        wrong_sync=int(wrong),
        messages_total=_count(kinds, np.ones(len(kinds), dtype=bool)),
        messages_until_convergence=_count(kinds, until),
        bytes_total=None if nbytes is None else int(nbytes.sum()),
        bytes_until_convergence=None if nbytes is None else int(nbytes[until].sum()),
    )


def _holds(times: np.ndarray, values: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(T,) bool: the step function (times, values (T, M)) equals ``target`` from times[k] on."""
    return np.all(np.asarray(values, dtype=bool) == np.asarray(target, dtype=bool), axis=-1)


def latest_conclusion(times: np.ndarray, values: np.ndarray, target: np.ndarray, t_start: float,
                      t_end: float) -> float:
    """The start of the last stretch in which the step function equals ``target``, when that stretch is
    still in force just before ``t_end``; a stretch begun before ``t_start`` counts at ``t_start``. NaN
    when the function does not equal ``target`` just before ``t_end`` (the authors' ``latest_positive``
    is then None)."""
    times = np.asarray(times, dtype=float)
    last = int(np.searchsorted(times, t_end, side="left")) - 1
    match = _holds(times, values, target)
    if last < 0 or not match[last]:
        return math.nan
    k = last
    while k > 0 and match[k - 1]:
        k -= 1
    return float(max(times[k], t_start))


def authors_metrics(
    times: np.ndarray,
    s: np.ndarray,
    true_class: int,
    *,
    t_start: float,
    t_end: float,
    message_times: Sequence[float] = (),
    message_kinds: Sequence[str] = (),
    message_senders: Sequence[int] | None = None,
) -> AuthorsSync:
    """Synchronization of one interval [``t_start``, ``t_end``) by the authors' rules (stage2/esb.py and
    esi.py ``check_quiet``/``cleanup``, stage1/Puresh.py ``binary_logger``): each robot's t* is its
    :func:`latest_conclusion` on y*; robots without one are dropped; Delta = max - min of the rest (None
    when no robot is left). ``messages_until_concluded``: per kind, the messages sent by a robot at a time
    it did not hold s = y*, summed over robots (None without ``message_senders``). Seconds."""
    times = np.asarray(times, dtype=float)
    s = np.asarray(s, dtype=bool)
    n, _, m = s.shape
    return robots_authors_metrics(
        [(times, s[i]) for i in range(n)], m, true_class, t_start=t_start, t_end=t_end,
        message_times=message_times, message_kinds=message_kinds, message_senders=message_senders,
    )


def robots_authors_metrics(
    robots: Sequence[tuple[np.ndarray, np.ndarray]],
    n_classes: int,
    true_class: int,
    *,
    t_start: float,
    t_end: float,
    message_times: Sequence[float] = (),
    message_kinds: Sequence[str] = (),
    message_senders: Sequence[int] | None = None,
) -> AuthorsSync:
    """:func:`authors_metrics` from each robot's own (times, s) step function."""
    n = len(robots)
    y = np.zeros(n_classes, dtype=bool)
    y[true_class] = True
    t_star = np.array([latest_conclusion(t, s, y, t_start, t_end) for t, s in robots])
    kept = t_star[~np.isnan(t_star)]
    delta = float(kept.max() - kept.min()) if kept.size else None
    counts = None
    if message_senders is not None:
        mt = np.asarray(message_times, dtype=float)
        senders = np.asarray(message_senders, dtype=np.int64)
        kinds = list(message_kinds)
        if not (mt.shape[0] == senders.shape[0] == len(kinds)):
            raise ValueError("message_times, message_kinds and message_senders differ in length")
        held = np.zeros(mt.shape[0], dtype=bool)
        if mt.size:
            ok = (senders >= 0) & (senders < n)
            order = np.argsort(np.where(ok, senders, -1), kind="stable")
            order = order[ok[order]]
            bounds = np.searchsorted(senders[order], np.arange(n + 1))
            for i, (times, s) in enumerate(robots):
                mine = order[bounds[i] : bounds[i + 1]]
                if not mine.size or not len(times):
                    continue
                k = np.searchsorted(times, mt[mine], side="right") - 1
                # the sender's belief in force when it sent (none before its first value)
                held[mine] = (k >= 0) & _holds(times, s, y)[np.maximum(k, 0)]
        counts = _count(kinds, ~held)
    return AuthorsSync(t_star=[None if math.isnan(t) else float(t) for t in t_star], concluded=int(kept.size),
                       delta_s=delta, messages_until_concluded=counts)


def belief_series(rows: np.ndarray, n_robots: int, n_classes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(times (T,), b (N, T, M), s (N, T, M)): every robot's beliefs as step functions on one time grid,
    from belief-log rows in beliefs.csv's column order (time_s, robot, P, I, b, s per class, anomaly),
    sorted by time. The grid is every row's time; a robot's beliefs are empty before its first row."""
    rows = np.asarray(rows, dtype=float).reshape(-1, 3 + 4 * n_classes)
    m = n_classes
    times = np.unique(rows[:, 0]) if len(rows) else np.zeros(0)
    b = np.zeros((n_robots, len(times), m), dtype=bool)
    s = np.zeros((n_robots, len(times), m), dtype=bool)
    for r in range(n_robots):
        mine = rows[rows[:, 1] == r]
        if not len(mine):
            continue
        # index of each grid time's latest row of this robot (-1 before its first row)
        k = np.searchsorted(mine[:, 0], times, side="right") - 1
        ok = k >= 0
        b[r, ok] = mine[k[ok], 2 + 2 * m : 2 + 3 * m] > 0.5
        s[r, ok] = mine[k[ok], 2 + 3 * m : 2 + 4 * m] > 0.5
    return times, b, s


def sync_block(
    beliefs: Any,
    segments: Sequence[Any],
    classes: Sequence[str],
    *,
    message_times: np.ndarray,
    message_kinds: Sequence[str],
    message_bytes: np.ndarray,
    message_senders: np.ndarray | None = None,
) -> SyncBlock:
    """summary.json's ``sync`` block: :func:`sync_metrics` for every behavior segment (objects with
    ``behavior``, ``start_s``, ``end_s`` and ``t_gt_s``, seconds), over the messages sent within it.

    ``beliefs``: each robot's step function (``beliefs.robots``, a ``RobotSeries`` per robot) and the
    number of belief-log rows they came from (``beliefs.n_rows``), as
    :class:`syncsbc.measure.belief_steps.BeliefSteps`; ``classes``: the class names in belief-vector
    order. A segment without t_GT, of a behavior not among ``classes``, or of a run without belief rows
    is unmeasured. ``message_*``: every broadcast (send time s, kind, size bytes, sending robot) in send
    order; each measured segment also gets its :func:`authors_metrics` (``authors``).
    """
    robots = beliefs.robots
    n, m = len(robots), len(classes)
    index = {c: i for i, c in enumerate(classes)}
    send_t = np.asarray(message_times, dtype=float)
    kinds = list(message_kinds)
    nbytes = np.asarray(message_bytes, dtype=np.int64)
    senders = None if message_senders is None else np.asarray(message_senders, dtype=np.int64)
    blocks = []
    for seg in segments:
        if seg.t_gt_s is None or seg.behavior not in index or not beliefs.n_rows:
            blocks.append(SyncSegment.unmeasured(seg.behavior, seg.start_s, n))
            continue
        in_seg = (send_t >= seg.start_s) & (send_t < seg.end_s)
        seg_kinds = [k for k, keep in zip(kinds, in_seg) if keep]
        metrics = robots_sync_metrics(
            robots, m, seg.t_gt_s, index[seg.behavior], t_end=seg.end_s,
            message_times=send_t[in_seg], message_kinds=seg_kinds, message_bytes=nbytes[in_seg],
        )
        segment = SyncSegment.of(seg.behavior, seg.start_s, metrics)
        segment.authors = robots_authors_metrics(
            [(t, s) for t, _, s in robots], m, index[seg.behavior], t_start=seg.start_s, t_end=seg.end_s,
            message_times=send_t[in_seg], message_kinds=seg_kinds,
            message_senders=None if senders is None else senders[in_seg],
        )
        blocks.append(segment)
    return SyncBlock.of_segments(blocks)
