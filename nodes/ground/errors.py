"""The error sources of seed 001 Table A-2 as ``Parameter``s (1-sigma = the table's 3-sigma / 3), the
Table A-3 noise, weights and biases, and the switches that turn groups of them off or scale them.

Units: GMs, C_R, C_D and the gravity-field error are fractional (a parameter value of 0.01 is a 1 %
error); planetary and station positions and the TDRS ephemeris are metres; troposphere and ionosphere
are fractions of the modelled delay; biases are metres.

Gravity-field error (POTERROR). The seed applies 300 % of the difference between two JGM-2 solutions
(JGM2F70 - JGM2CL7, not public) to degree and order 30. Here the difference is that of two published
fields, JGM-3 - JGM-2 (``nodes.ground.dynamics.error_field``), with the same 300 % (3-sigma 3.0 of
a unit scale on the difference). The README compares the two.

Correlation across spacecraft (Appendix B): dynamic sources, station locations and range biases are
correlated; troposphere, ionosphere, clock terms and TDRS ephemeris (the seed's less optimistic
choice) are not.

Switches (``consider`` in a scenario): a group name or a parameter name mapped to true (the table's
value), false (off) or a factor on the table's 3-sigma; ``ALL`` applies to every parameter, a group
overrides ``ALL`` and a parameter name its group.
"""

from __future__ import annotations

from collections.abc import Mapping

from nodes.ground.lincov import Parameter

# Table A-3, 1-sigma: noise and data weight per tracker type and measurement type; range bias 3-sigma.
# One-way Doppler ("rate1") has no Table A-3 entry: it takes the two-way Doppler figures (assumption).
TABLE_A3_NOISE = {"dsn": {"range": 3.00, "rate": 0.001}, "sn": {"range": 1.50, "rate": 0.00282}}
TABLE_A3_WEIGHT = {"dsn": {"range": 20.00, "rate": 0.1}, "sn": {"range": 30.00, "rate": 0.131}}
RANGE_BIAS_3SIGMA = {"dsn": 15.0, "sn": 7.0}  # m

# name -> 3-sigma, fractional or metres as above
DYNAMIC_3SIGMA = {
    "EARTH-GM": 0.03e-6,
    "LUNAR-GM": 10e-6,
    "SOLAR-GM": 10e-6,
    "LUNAR-X": 30.0,
    "LUNAR-Y": 30.0,
    "LUNAR-Z": 60.0,
    "SOLAR-X": 5000.0,
    "SOLAR-Y": 5000.0,
    "SOLAR-Z": 5000.0,
    "POTERROR": 3.0,
    "SOLRAD": 0.30,
    "USERDRAG": 0.30,
}
SOLVE_FOR_APRIORI_3SIGMA = {"SOLRAD": 5.0, "USERDRAG": 5.0}  # 500 % when solved for
# Spacecraft clock (one-way Doppler only), 1-sigma, range-rate units: the MMS USO's initial drift and
# drift-rate uncertainties of seed 000, Table 1 (46 mm/s, 2.3 um/s^2). Uncorrelated between spacecraft.
CLOCK_SIGMA = {"CLKDRIFT": 0.046, "CLKACCEL": 2.3e-6}
STATION_3SIGMA = 3.0  # m, local X, Y, Z
TDRS_EPHEMERIS_3SIGMA = {"H": 5.0, "C": 10.0, "A": 20.0}  # m, height, cross-track, along-track
TROPO_3SIGMA = 0.45
IONO_3SIGMA = 1.00

_PREFIX_GROUPS = {
    "XLT-": "STATION", "YLT-": "STATION", "ZLT-": "STATION", "TRP-": "TROPO", "ION-": "IONO",
    "MEASBI-": "MEASBI", "EPHERTDR-": "EPHERTDR", "CLK": "CLOCK", "LUNAR-": "LUNAR-POS", "SOLAR-": "SOLAR-POS",
}  # fmt: skip
GROUPS = (
    "EARTH-GM", "LUNAR-GM", "SOLAR-GM", "LUNAR-POS", "SOLAR-POS", "POTERROR", "SOLRAD", "USERDRAG",
    "STATION", "TROPO", "IONO", "MEASBI", "EPHERTDR", "CLOCK",
)  # fmt: skip


def group_of(name: str) -> str:
    """The switch group of a parameter name (e.g. "ION-GWMK" -> "IONO")."""
    if name in GROUPS:
        return name
    for prefix, group in _PREFIX_GROUPS.items():
        if name.startswith(prefix):
            return group
    raise KeyError(f"error source {name!r} belongs to no group")


def factor(name: str, switches: Mapping[str, float]) -> float:
    """The factor on ``name``'s table 3-sigma under ``switches`` (parameter > group > ALL > 1)."""
    return float(switches.get(name, switches.get(group_of(name), switches.get("ALL", 1.0))))


def dynamic_parameters(names: list[str]) -> list[Parameter]:
    """The dynamic error sources the dynamics has (``DynamicsConfig.parameter_names``)."""
    return [Parameter(n, DYNAMIC_3SIGMA[n] / 3.0, True) for n in names]


def site_parameters(site: str, kind: str, relay: str | None) -> list[Parameter]:
    """Error sources attached to one tracker: its station (or SN terminal) and relay."""
    out = [Parameter(f"{a}LT-{site}", STATION_3SIGMA / 3.0, True) for a in "XYZ"]
    out += [
        Parameter(f"TRP-{site}", TROPO_3SIGMA / 3.0, False),
        Parameter(f"ION-{site}", IONO_3SIGMA / 3.0, False),
        Parameter(f"MEASBI-{site}", RANGE_BIAS_3SIGMA[kind] / 3.0, True),
    ]
    if relay is not None:
        out += [Parameter(f"EPHERTDR-{relay}-{a}", s / 3.0, False) for a, s in TDRS_EPHEMERIS_3SIGMA.items()]
    return out


def clock_parameters() -> list[Parameter]:
    return [Parameter(n, s, False) for n, s in CLOCK_SIGMA.items()]


def switched(params: list[Parameter], switches: Mapping[str, float]) -> list[Parameter]:
    """The parameters with their sigmas scaled by the switches; those switched off left out."""
    out = []
    for p in params:
        f = factor(p.name, switches)
        if f > 0.0:
            out.append(Parameter(p.name, p.sigma * f, p.correlated))
    return out


def apriori_sigma(p: Parameter) -> float:
    """A priori 1-sigma of a parameter solved for: the seed's 500 % for C_D and C_R, else its table
    uncertainty (unscaled by the switches)."""
    return SOLVE_FOR_APRIORI_3SIGMA[p.name] / 3.0 if p.name in SOLVE_FOR_APRIORI_3SIGMA else p.sigma


def link_sigmas(table: Mapping, kind: str, tracker: str, overrides: list[Mapping]) -> dict[str, float]:
    """1-sigma per measurement type ("range", "rate", "rate1") of one tracker (kind "dsn" or "sn"):
    ``table`` (Table A-3) with each override mapping applied in turn, its tracker-kind entry then its
    tracker entry. One-way Doppler takes the (two-way) Doppler figure."""
    out = dict(table[kind])
    for spec in overrides:
        out.update(spec.get(kind, {}))
        out.update(spec.get(tracker, {}))
    out["rate1"] = out["rate"]
    return out
