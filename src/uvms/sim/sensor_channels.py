"""A sensor suite of named channels: noise, bias, bias drift, quantization, delay and sample rate.

Each channel stands for one instrument and measures a set of coordinates (``q``)
or of their rates (``q̇``)::

    [sensors]
    type = "channels"
    [sensors.depth]          # a pressure sensor
    noise_std = 0.02         # [m] white noise
    rate = 10.0              # [Hz]
    [sensors.velocity]       # a DVL
    noise_std = 0.01
    bias_walk = 0.001        # [m/s/√s]
    delay = 20               # [control periods]

======== ==== ======================================================
channel  of   default coordinates (from ``chain_of(model)``)
======== ==== ======================================================
position q    the vehicle's translational coordinates but ``z``
depth    q    ``z``
attitude q    the vehicle's revolute coordinates
velocity q̇   every vehicle coordinate
joints   q    the arm's coordinates (those not in ``chain.vehicle``)
joint_rates q̇ the arm's coordinates
======== ==== ======================================================

At the control sample ``k`` a channel that takes a sample reports, for each of its
quantities ``x`` (a ``q_i`` or a ``q̇_i``),

``y_k = Q(x_{k−d} + b + w_k + σ n_k)``,  ``w_0 = 0``,  ``w_{k+1} = w_k + β √L m_k``,

with ``d`` the delay in control periods (``x_{k−d} = x_0`` while ``k < d``), ``b`` the
constant bias, ``w`` the bias random walk of intensity ``β`` [unit/√s] (so that
``Var w(t) = β² t``), ``n_k``, ``m_k`` independent standard normal numbers and
``Q(v) = ⌊v/Δ + 1/2⌋ Δ`` the quantizer of step ``Δ`` (none for ``Δ = 0``).  A channel
of rate ``f`` takes its ``j``-th sample at the first control sample at or after
``j/f``, i.e. when ``⌊k L f⌋`` changes, and holds it in between (every sample when
``rate`` is omitted).  Quantities no channel covers are measured exactly.

The noise and the walks are drawn before the loop from the run's seed, one row per
control sample and one column per perturbed quantity (each quantity from its own
sub-stream, so adding a channel does not change another's noise): reruns are
bitwise identical.  Compiled signature: ``sensor_measure(sp, ss, k, t, q, qd, qm, qdm)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numba as nb
import numpy as np

from uvms.cache import numba_cache_depends_on
from uvms.errors import ConfigError
from uvms.parts import BuildContext, Layout, check_keys
from uvms.sim.sensors import SENSORS, Sensor
from uvms.validation import Range, Spec, type_name

__all__ = ["CHANNELS", "Channel", "ChannelSensor", "channels_measure", "default_coordinates"]

#: Channel name -> (what it measures: "q" or "qd", unit of its values).
CHANNELS: dict[str, tuple[str, str]] = {
    "position": ("q", "m"),
    "depth": ("q", "m"),
    "attitude": ("q", "rad"),
    "velocity": ("qd", "m/s or rad/s"),
    "joints": ("q", "rad or m"),
    "joint_rates": ("qd", "rad/s or m/s"),
}

#: Longest transport delay [control periods]: the ring buffer holds delay + 1 rows of 2n.
MAX_DELAY = 1000

#: Sub-stream of the run's seed the channels draw from (``default_rng([seed, STREAM, ...])``).
STREAM = 0x5E5C


def _channel_specs(unit: str) -> dict[str, Spec]:
    """The keys of one channel's table, with the unit of the channel's values."""
    return {
        "noise_std": Spec("number", Range(low=0.0, unit=unit), default=0.0, doc="white noise σ"),
        "bias": Spec("number", Range(unit=unit), default=0.0, doc="constant bias b"),
        "bias_walk": Spec(
            "number",
            Range(low=0.0, unit=f"{unit} per √s"),
            default=0.0,
            doc="random-walk intensity β of the bias: w_{k+1} = w_k + β √L n_k, Var w(t) = β² t",
        ),
        "quantization": Spec(
            "number", Range(low=0.0, unit=unit), default=0.0, doc="quantizer step Δ: ⌊v/Δ + 1/2⌋ Δ (0: none)"
        ),
        "delay": Spec(
            "number",
            Range(kind="int", low=0, high=MAX_DELAY, unit="control periods"),
            default=0,
            doc="transport delay in whole control periods",
        ),
        "rate": Spec(
            "number",
            Range(low=0.0, low_open=True, unit="Hz", why="at most 1/controller.L and at least 1/duration"),
            default=None,
            doc="sample rate, held between samples (omitted: every control period)",
        ),
        "coordinates": Spec(
            "coordinates",
            default=None,
            doc="names of the model's coordinates the channel measures (omitted: the channel's default set)",
        ),
    }


#: Every channel's keys.
CHANNEL_SPECS: dict[str, dict[str, Spec]] = {ch: _channel_specs(unit) for ch, (_, unit) in CHANNELS.items()}
#: The keys of a channel's table, in order.
CHANNEL_KEYS = tuple(CHANNEL_SPECS["position"])


@dataclasses.dataclass(frozen=True)
class Channel:
    """One instrument of a :class:`ChannelSensor`.

    Parameters
    ----------
    name : str
        One of ``CHANNELS``: what it measures and its default coordinates.
    noise_std : float
        Standard deviation σ of the white noise [unit of the channel].
    bias : float
        Constant bias b [unit].
    bias_walk : float
        Intensity β of the bias random walk [unit/√s].
    quantization : float
        Quantizer step Δ [unit]; 0: none.
    delay : int
        Transport delay [control periods], 0 … 1000.
    rate : float or None
        Sample rate [Hz]; ``None``: every control period.
    coordinates : tuple of str or None
        Coordinates measured; ``None``: the channel's default set (needs the model).
    """

    name: str
    noise_std: float = 0.0
    bias: float = 0.0
    bias_walk: float = 0.0
    quantization: float = 0.0
    delay: int = 0
    rate: float | None = None
    coordinates: tuple[str, ...] | None = None

    @classmethod
    def from_table(cls, name: str, table: Any, prefix: str) -> Channel:
        """Check a channel's scenario table and build the channel.

        Parameters
        ----------
        name : str
            The channel (a key of ``CHANNELS``).
        table : mapping
            Its table.
        prefix : str
            Dotted name of the table (``"sensors.depth"``).

        Returns
        -------
        Channel
        """
        if not isinstance(table, Mapping):
            raise ConfigError(
                prefix,
                f"must be a table, got {type_name(table)} {table!r}",
                "a table of " + ", ".join(CHANNEL_KEYS),
            )
        check_keys(table, CHANNEL_KEYS, prefix)
        specs = CHANNEL_SPECS[name]
        kw: dict[str, Any] = {}
        for key in ("noise_std", "bias", "bias_walk", "quantization", "delay", "rate"):
            if key in table:
                kw[key] = specs[key].check(f"{prefix}.{key}", table[key])
        if "coordinates" in table:
            kw["coordinates"] = _coordinate_list(f"{prefix}.coordinates", table["coordinates"])
        return cls(name, **kw)

    def checked(self, prefix: str) -> Channel:
        """The channel with every value checked, as :meth:`from_table` does.

        Parameters
        ----------
        prefix : str
            Dotted name of its table, for error messages.

        Returns
        -------
        Channel
        """
        table: dict[str, Any] = {
            k: getattr(self, k) for k in ("noise_std", "bias", "bias_walk", "quantization", "delay")
        }
        if self.rate is not None:
            table["rate"] = self.rate
        if self.coordinates is not None:
            table["coordinates"] = list(self.coordinates)
        return Channel.from_table(self.name, table, prefix)

    def to_table(self) -> dict[str, Any]:
        """The channel's resolved scenario table (``rate`` and ``coordinates`` only when given)."""
        out: dict[str, Any] = {
            k: getattr(self, k) for k in ("noise_std", "bias", "bias_walk", "quantization", "delay")
        }
        if self.rate is not None:
            out["rate"] = self.rate
        if self.coordinates is not None:
            out["coordinates"] = list(self.coordinates)
        return out


def _coordinate_list(field: str, value: Any) -> tuple[str, ...]:
    if not isinstance(value, (list, tuple)):
        raise ConfigError(field, f"must be a list of coordinate names, got {type_name(value)} {value!r}")
    for i, name in enumerate(value):
        if not isinstance(name, str):
            raise ConfigError(f"{field}[{i}]", f"must be a coordinate name, got {type_name(name)} {name!r}")
    if len(set(value)) != len(value):
        raise ConfigError(field, f"names a coordinate twice: {list(value)}", "distinct coordinate names")
    return tuple(value)


def default_coordinates(model: Any) -> dict[str, tuple[str, ...]]:
    """Each channel's default coordinates for a model (the table in the module docstring).

    Parameters
    ----------
    model : uvms.model.Model
        The plant's model; its geometry is ``uvms.model.kinematics.chain_of(model)``.

    Returns
    -------
    dict of str to tuple of str
    """
    from uvms.model.kinematics import chain_of

    chain = chain_of(model)
    vehicle = tuple(name for name, _, _ in chain.vehicle)
    prismatic = tuple(name for name, joint, _ in chain.vehicle if joint == "prismatic")
    revolute = tuple(name for name, joint, _ in chain.vehicle if joint == "revolute")
    arm = tuple(name for name in chain.coordinates if name not in vehicle)
    return {
        "position": tuple(c for c in prismatic if c != "z"),
        "depth": tuple(c for c in prismatic if c == "z"),
        "attitude": revolute,
        "velocity": vehicle,
        "joints": arm,
        "joint_rates": arm,
    }


# the cached code of this module's functions is kept in the uvms cache, named by content
numba_cache_depends_on(__file__, ())


@nb.njit(cache=True)
def channels_measure(
    sp: tuple[np.ndarray, ...],
    ss: np.ndarray,
    k: int,
    t: float,
    q: np.ndarray,
    qd: np.ndarray,
    qm: np.ndarray,
    qdm: np.ndarray,
) -> None:
    """The channels' measurement at sample ``k`` (module docstring), without allocation.

    Parameters
    ----------
    sp : tuple of ndarray
        ``(draws, slots, slot_values, rate_L, offsets)`` from :meth:`ChannelSensor.pack`:
        ``draws[k, c]`` the pre-drawn walk plus white noise of column ``c``; one row of
        ``slots`` per measured quantity, ``(index in (q, q̇), channel, draws column or
        −1, delay)``, and of ``slot_values``, ``(bias, quantizer step)``;
        ``rate_L[c] = f_c L`` of each channel (1: every sample); the state's offsets.
    ss : ndarray
        State: the held outputs (2n), each channel's last sample index and a ring of the
        last ``delay + 1`` true values (rows of 2n); updated in place.
    k : int
        Control sample (called once for each, in order, from ``k = 0``).
    t : float
        Its time [s] (unused: the sampling follows ``k``).
    q, qd : ndarray (n,)
        True state.
    qm, qdm : ndarray (n,)
        Receive the measurement.
    """
    draws, slots, values, rate_l, off = sp
    n = q.shape[0]
    width = 2 * n
    held, last, ring = off[0], off[1], off[2]
    depth = (off[3] - ring) // width
    for i in range(n):
        qm[i] = q[i]
        qdm[i] = qd[i]
    row = k % depth
    for s in range(slots.shape[0]):
        qi = slots[s, 0]
        v = q[qi] if qi < n else qd[qi - n]
        if k == 0:  # no past yet: the delayed value is the first one
            for r in range(depth):
                ss[ring + r * width + qi] = v
        else:
            ss[ring + row * width + qi] = v
        c = slots[s, 1]
        x = k * rate_l[c]
        # the sample index; the margins absorb the rounding of k f L when f divides 1/L
        j = math.floor(x + 1e-9 + 1e-12 * x)
        if k == 0 or j != ss[last + c]:
            d = slots[s, 3]
            y = ss[ring + ((k - d + depth) % depth) * width + qi] + values[s, 0]
            col = slots[s, 2]
            if col >= 0:
                y += draws[k, col]
            step = values[s, 1]
            if step > 0.0:
                y = math.floor(y / step + 0.5) * step
            ss[held + qi] = y
        if qi < n:
            qm[qi] = ss[held + qi]
        else:
            qdm[qi - n] = ss[held + qi]
    for c in range(rate_l.shape[0]):
        x = k * rate_l[c]
        ss[last + c] = math.floor(x + 1e-9 + 1e-12 * x)


@SENSORS.register
@dataclasses.dataclass(frozen=True)
class ChannelSensor(Sensor):
    """Named sensor channels with noise, bias, bias walk, quantization, delay and rate.

    Parameters
    ----------
    channels : tuple of Channel
        At most one of each name of ``CHANNELS``.
    table : str
        Dotted name of the scenario table, for error messages (``"sensors"``).
    """

    type_name: ClassVar[str] = "channels"
    #: The channels' keys as the key table lists them, ``"<channel>.<key>"``.
    keys: ClassVar[tuple[str, ...]] = tuple(f"{ch}.{k}" for ch, specs in CHANNEL_SPECS.items() for k in specs)
    defaults: ClassVar[dict[str, Any]] = {
        f"{ch}.{k}": spec.default for ch, specs in CHANNEL_SPECS.items() for k, spec in specs.items()
    }
    measure: ClassVar[Any] = channels_measure
    #: Draws its noise and walks before the run (at most 2n columns, counted in the run's memory).
    draws_noise: ClassVar[bool] = True

    channels: tuple[Channel, ...] = ()
    table: str = "sensors"

    def __post_init__(self) -> None:
        seen = set()
        checked = []
        for ch in self.channels:
            if not isinstance(ch, Channel) or ch.name not in CHANNELS:
                name = getattr(ch, "name", ch)
                raise ConfigError(f"{self.table}.{name}", "unknown channel", ", ".join(CHANNELS))
            if ch.name in seen:
                raise ConfigError(f"{self.table}.{ch.name}", "given twice", "one table per channel")
            seen.add(ch.name)
            checked.append(ch.checked(f"{self.table}.{ch.name}"))
        object.__setattr__(self, "channels", tuple(checked))

    @property
    def layout(self) -> Layout:  # type: ignore[override]
        """``held`` (2n), ``last_sample`` (one per channel), ``ring`` ((max delay + 1) × 2n)."""
        depth = 1 + max((ch.delay for ch in self.channels), default=0)
        return Layout(
            held=lambda n: 2 * n, last_sample=max(1, len(self.channels)), ring=lambda n: depth * 2 * n
        )

    # -- scenario table ----------------------------------------------------------------
    @classmethod
    def key_specs(cls) -> dict[str, Spec]:
        """Every channel's keys, as ``"<channel>.<key>"``."""
        return {f"{ch}.{key}": spec for ch, specs in CHANNEL_SPECS.items() for key, spec in specs.items()}

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> ChannelSensor:
        """Build the suite from its table: ``type`` and one sub-table per channel.

        Parameters
        ----------
        cfg : mapping
            The ``[sensors]`` table.
        n : int
            Number of coordinates (the channels' coordinates are checked against the
            model in :meth:`check_setup`).
        prefix : str
            Dotted table name.

        Returns
        -------
        ChannelSensor
        """
        check_keys(cfg, ("type", *CHANNELS), prefix)
        channels = tuple(Channel.from_table(ch, cfg[ch], f"{prefix}.{ch}") for ch in CHANNELS if ch in cfg)
        return cls(channels=channels, table=prefix)

    @classmethod
    def resolve(cls, cfg: Mapping[str, Any], n: int, prefix: str) -> dict[str, Any]:
        """The table with every channel's numeric keys filled in.

        ``rate`` and ``coordinates`` stay absent when not given: their defaults depend on
        the control period and the model.

        Parameters
        ----------
        cfg : mapping
            The ``[sensors]`` table.
        n : int
            Number of coordinates.
        prefix : str
            Dotted table name.

        Returns
        -------
        dict
        """
        part = cls.from_config(cfg, n, prefix)
        return {"type": cls.type_name, **{ch.name: ch.to_table() for ch in part.channels}}

    # -- the run -----------------------------------------------------------------------
    def check_setup(self, model: Any, L: float, duration: float, prefix: str) -> None:
        """Check the channels' coordinates against the model and their rates against ``L`` and the duration.

        Parameters
        ----------
        model : Model
            The plant's model.
        L : float
            Control period [s].
        duration : float
            Simulated time [s].
        prefix : str
            Dotted table name.
        """
        self._slots(tuple(model.names), model, L, duration, prefix)

    def _slots(
        self, names: Sequence[str], model: Any, L: float, duration: float, prefix: str
    ) -> list[tuple[int, int]]:
        """``(index in (q, q̇), channel index)`` of every measured quantity, sorted; checks."""
        for ch in self.channels:
            if ch.rate is None:
                continue
            field = f"{prefix}.{ch.name}.rate"
            allowed = f"[{1.0 / duration:g}, {1.0 / L:g}] Hz: from 1/duration to 1/controller.L"
            if ch.rate * L > 1.0 + 1e-9:
                raise ConfigError(field, f"{ch.rate:g} Hz is faster than the control rate 1/L", allowed)
            if ch.rate * duration < 1.0 - 1e-9:
                raise ConfigError(field, f"{ch.rate:g} Hz is a sample rate slower than 1/duration", allowed)
        defaults: dict[str, tuple[str, ...]] | None = None
        index = {name: i for i, name in enumerate(names)}
        n = len(names)
        owner: dict[int, str] = {}
        for ch in self.channels:
            field = f"{prefix}.{ch.name}.coordinates"
            coords = ch.coordinates
            if coords is None:
                if model is None:
                    raise ConfigError(
                        field,
                        "has no default without the plant's model (BuildContext.model)",
                        "a list of coordinate names",
                    )
                if defaults is None:
                    defaults = default_coordinates(model)
                coords = tuple(name for name in defaults[ch.name] if name in index)
            of_rates = CHANNELS[ch.name][0] == "qd"
            for i, name in enumerate(coords):
                if name not in index:
                    raise ConfigError(
                        f"{field}[{i}]" if ch.coordinates is not None else field,
                        f"{name!r} is not a coordinate of the model",
                        ", ".join(names),
                    )
                qi = index[name] + (n if of_rates else 0)
                if qi in owner:
                    what = "rate" if of_rates else "value"
                    raise ConfigError(
                        field,
                        f"measures the {what} of {name!r}, already measured by {prefix}.{owner[qi]}",
                        "each coordinate's value and rate in at most one channel",
                    )
                owner[qi] = ch.name
        chan = {ch.name: c for c, ch in enumerate(self.channels)}
        return sorted((qi, chan[name]) for qi, name in owner.items())

    def pack(self, ctx: BuildContext) -> tuple[np.ndarray, ...]:
        """``(draws, slots, slot_values, rate_L, offsets)`` for the run (see ``channels_measure``).

        Parameters
        ----------
        ctx : BuildContext
            The run; ``ctx.model`` gives the default coordinates.

        Returns
        -------
        tuple of numpy.ndarray
        """
        n, L = ctx.n, ctx.L
        slots = self._slots(ctx.names, ctx.model, L, ctx.nsteps * L, self.table)
        rows = ctx.nsteps + 1
        table = np.zeros((len(slots), 4), dtype=np.int64)
        values = np.zeros((len(slots), 2))
        perturbed = [s for s, (_, c) in enumerate(slots) if self._draws(self.channels[c])]
        draws = np.zeros((rows, len(perturbed)) if perturbed else (1, 0))
        for s, (qi, c) in enumerate(slots):
            ch = self.channels[c]
            table[s] = (qi, c, -1, ch.delay)
            values[s] = (ch.bias, ch.quantization)
        for col, s in enumerate(perturbed):
            qi, c = slots[s]
            ch = self.channels[c]
            table[s, 2] = col
            if ch.noise_std > 0.0:
                white = np.random.default_rng([ctx.seed, STREAM, qi, 0]).standard_normal(rows)
                draws[:, col] = ch.noise_std * white
            if ch.bias_walk > 0.0 and rows > 1:
                steps = np.random.default_rng([ctx.seed, STREAM, qi, 1]).standard_normal(rows - 1)
                draws[1:, col] += np.cumsum(ch.bias_walk * math.sqrt(L) * steps)
        rate_l = np.ones(max(1, len(self.channels)))
        for c, ch in enumerate(self.channels):
            if ch.rate is not None and ch.rate * L < 1.0 - 1e-12:
                rate_l[c] = ch.rate * L
        return (np.ascontiguousarray(draws), table, values, rate_l, self.layout.offsets(n))

    @staticmethod
    def _draws(ch: Channel) -> bool:
        return ch.noise_std > 0.0 or ch.bias_walk > 0.0
