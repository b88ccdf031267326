"""Every parameter of core.decompose in one table: name, label, tooltip, type, range,
default, preset values and command-line flag.

The N-panel's properties (properties.py), the batch command's options and the argv it
hands to folder workers (batch.py), the report's ``parameters`` block and the core's one
range check (``check``) are all made from ``PARAMETERS``. Adding a parameter is one row
here plus the code that uses it.

Plain Python (no bpy, numpy or scipy): the panel must register, and ``--help`` work, in a
Blender whose Python has no scipy yet.
"""

import os
from dataclasses import dataclass


def machine_cores():
    """The processor cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


@dataclass(frozen=True)
class Parameter:
    name: str  # keyword of core.decompose
    type: type  # float, int, bool or str
    default: object = None  # decompose's default (or a function giving it); None: the preset's
    presets: dict = None  # {preset: value} for the options a preset sets
    low: float = None  # range, inclusive; None: unbounded
    high: float = None
    choices: tuple = ()  # for str: ((value, label, tooltip), ...)
    label: str = ""  # shown in the N-panel; "" for options only code sets
    tooltip: str = ""
    flag: str = ""  # command-line option; a bool's flag turns it off ("--no-...")
    metavar: str = ""
    # The N-panel cannot show None: `panel_default` is the value it starts from, and the
    # preset's value is asked for by a checkbox (`auto_toggle`: (property name, label,
    # tooltip)), never by a magic value.
    panel_default: object = None
    auto_toggle: tuple = ()
    soft_max: float = None
    subtype: str = "NONE"
    advanced: bool = True  # in the panel's Advanced section (else in its main section)

    @property
    def in_panel(self):
        return bool(self.label)

    @property
    def who(self):
        """The parameter as messages name it: its label, keyword and flag."""
        names = ", ".join(filter(None, (self.name, self.flag)))
        return f"{self.label} ({names})" if self.label else self.name

    def bounds(self):
        """'between 0 and 1', 'at least 1', ... (the range in words)."""
        if self.choices:
            return "one of " + ", ".join(repr(c[0]) for c in self.choices)
        low, high = (_number(b) for b in (self.low, self.high))
        if self.low is not None and self.high is not None:
            return f"between {low} and {high}"
        return f"at least {low}" if self.low is not None else (f"at most {high}" if self.high is not None else "")

    def help(self):
        """The batch command's --help line."""
        default = self.presets and self.presets.get("default")
        default = _number(self.default if self.default is not None else default)
        text = f"{self.label}: {self.tooltip[0].lower()}{self.tooltip[1:]}"
        if self.type is bool:
            return f"{text} (the preset turns it on; this flag turns it off)"
        if callable(self.default):
            return f"{text}; {self.bounds()} (default: all of this computer's, {self.default()})"
        if self.auto_toggle:
            return f"{text}; {self.bounds()} (default: the preset's, {default})"
        return f"{text}; {self.bounds()} (default {default})" if not self.choices else f"{text} (default {default})"


def _number(value):
    return f"{value:.4g}" if isinstance(value, float) else str(value)


PRESET_ITEMS = (("default", "Default", "The paper's method with the fixes that measure better"),
                ("paper", "Paper", "The paper taken as literally as it can run"))

# "paper" is the literal reading, with only the fixes it cannot run without: p normalised
# by (max - min) as its text says (Eq. 5 as printed divides by max), the first component's
# sign fixed, and noise maxima filtered. "default" adds what the measurements favour.
PARAMETERS = (
    # The paper's parameters (§2.1 smoothing, §2.3 coordinate weight).
    Parameter("delta", float, default=0.5, low=0.0, high=1.0, label="Smoothing Step δ",
              tooltip="How far each vertex moves towards the average of its neighbours in one "
                      "smoothing iteration; smoothing removes small bumps before the analysis",
              flag="--delta", metavar="D", advanced=False),
    Parameter("iterations", int, default=100, low=0, high=10000, soft_max=500, label="Iterations",
              tooltip="Number of smoothing iterations; more removes larger details",
              flag="--iterations", metavar="N", advanced=False),
    Parameter("lam", float, default=1 / 3, low=0.0, high=1.0, label="Coordinate Weight λ",
              tooltip="Weight of the face positions against the protrusion degree in the PCA "
                      "features; lower lets protrusion alone decide what sticks out",
              flag="--lambda", metavar="L", advanced=False),
    # The part tree (core/part_tree.py). On the PSB development models the leaves at
    # depth 2 score 0.164 all, 0.110 limbs (Rand index error, against 0.181 and 0.116 at
    # depth 1; 0.163 and 0.110 at depth 3), at half the tree's cost of depth 3 (python -m
    # bench.evaluate --depth N). A limb of three bones needs depth 3 (the articulated
    # creatures' median joint-centre error 0.040 at depth 3, 0.086 at 2: bench.articulated).
    Parameter("depth", int, default=2, low=1, high=8, soft_max=4, label="Depth",
              tooltip="Levels of the part tree: 1 finds the parts; 2 also splits each part at "
                      "its joints and into its own parts (a hand into fingers); more goes deeper",
              flag="--depth", metavar="N", advanced=False),
    # Advanced.
    Parameter("preset", str, default="default", choices=PRESET_ITEMS, label="Preset",
              tooltip="Variant of the method", flag="--preset"),
    Parameter("n_base", int, presets=dict(default=128, paper=128), low=1, label="Base Patches",
              tooltip="Number of equal-area patches the protrusion degree is measured from; "
                      "more is more exact and slower",
              flag="--base-patches", metavar="K", panel_default=128, soft_max=500,
              auto_toggle=("use_auto_base", "Automatic Base Patches",
                           "Use the preset's number of base patches")),
    Parameter("persistence", float, presets=dict(default=0.10, paper=0.08), low=0.0, high=1.0,
              label="Part Filtering",
              tooltip="Bumps rising less than this share of the first component's range are "
                      "not parts; higher gives fewer parts",
              flag="--part-filtering", metavar="F", panel_default=0.08, subtype="FACTOR",
              auto_toggle=("use_auto_filtering", "Automatic Part Filtering",
                           "Use the preset's threshold for ignoring small bumps")),
    Parameter("boundary_cleanup", bool, presets=dict(default=True, paper=True),
              label="Boundary Clean-up",
              tooltip="Replace the saw-toothed border of each part by a shortest path",
              flag="--no-boundary-cleanup", panel_default=True),
    # The skin weights' blend at each joint (core/rig.py: Create Armature and the Smooth Skin
    # Weights output; decompose only carries it into the report). Its default is
    # core.rig.DEFAULT_BLEND (a test keeps the two equal), measured there.
    Parameter("blend_width", float, default=1.0, low=0.01, high=10.0, soft_max=3.0,
              label="Blend Width",
              tooltip="Half-width of the skin weights' smooth blend on each side of a joint, "
                      "in joint radii (for Create Armature and Smooth Skin Weights)",
              flag="--blend-width", metavar="W"),
    # How many of the machine's cores the core may use (core/cores.py: the patch graph's
    # Dijkstras in worker processes, the mirror test's queries on threads); the labels do
    # not depend on it. Unset: all of them. A folder batch shares them out between its
    # workers (one each when there are as many workers as cores).
    Parameter("cores", int, default=machine_cores, low=1, high=1024, label="Cores",
              tooltip="How many processor cores the analysis may use",
              flag="--cores", metavar="N", panel_default=1,
              auto_toggle=("use_all_cores", "All Cores", "Use every core of this computer")),
    # Options only code sets (decompose(..., cut="zero")): the presets' differences.
    Parameter("cut", str, presets=dict(default="neck", paper="zero"),
              choices=(("neck", "", ""), ("merge", "", ""), ("zero", "", ""))),
    Parameter("align_axes", bool, presets=dict(default=True, paper=False)),
    Parameter("protrusion_normalisation", str, presets=dict(default="range", paper="range"),
              choices=(("range", "", ""), ("max", "", ""))),
    # Band half-width of the border clean-up, in units of the part's radius at its border.
    Parameter("band_width", float, presets=dict(default=0.75, paper=0.75), low=0.0),
    Parameter("max_border_ratio", float, presets=dict(default=10.0, paper=0.0), low=0.0),
    Parameter("drop_hollows", bool, presets=dict(default=True, paper=False)),
    # The body test (core/pipeline.py): a part's region larger than this many times the area
    # left for the body (covered by no region) has flooded the body and is cut back at its
    # neck. With few limbs a limb's region grows down to where it meets the other's, across
    # the body, and takes the body with it; its border (around the other limb's root) stays
    # short, so the border test does not catch it. Measured on the 40 hard creatures
    # (python -m bench.hard_creatures): without it the body kept 0 % of its faces on
    # creatures 7 and 35 (two limbs); at 3 it keeps 99 % on both, at 4 creature 7 fails
    # again. On PSB: at 1 it costs Human 1 +0.09 and the Pliers +0.01-0.05 each, at 2-3
    # those are back to their earlier scores. Only one region may flood the body: when two
    # outgrow what is left (the two lenses of a pair of glasses, 9-35 times the bridge
    # between them), the body is that bridge and nothing is cut; at 3 the Glasses lost
    # 0.056 before that rule, with it they keep their earlier 0.280.
    Parameter("body_test", float, presets=dict(default=3.0, paper=0.0), low=0.0),
    # Bilateral symmetry (core/symmetry.py, which measures it; its MIRROR_TOLERANCE is the
    # default, a test keeps the two equal): a principal plane is a mirror plane when 95 % of
    # the area mirrors to within this many face spacings; mirrored parts are then cut alike.
    Parameter("mirror_tolerance", float, presets=dict(default=1.5, paper=0.0), low=0.0),
)

BY_NAME = {p.name: p for p in PARAMETERS}
PRESETS = {preset: {p.name: p.presets[preset] for p in PARAMETERS if p.presets}
           for preset, _, _ in PRESET_ITEMS}
PANEL = tuple(p for p in PARAMETERS if p.in_panel)
CLI = tuple(p for p in PARAMETERS if p.flag)


class ParameterError(ValueError):
    """A parameter out of its range; the message names it."""


def check(values):
    """Return `values` ({name: value}, None meaning the preset's) converted to the table's
    types; raise ParameterError naming the first parameter outside its range."""
    out = {}
    for name, value in values.items():
        p = BY_NAME.get(name)
        if p is None:
            raise TypeError(f"decompose() got an unexpected option {name!r}")
        if value is None:
            out[name] = None
            continue
        if p.choices:
            if value not in [c[0] for c in p.choices]:
                raise ParameterError(f"{p.who} must be {p.bounds()}, got {value!r}.")
            out[name] = value
            continue
        if p.type is bool:
            out[name] = bool(value)
            continue
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{p.who} must be a number, got {value!r}.") from None
        whole = p.type is int
        if number != number or number in (float("inf"), float("-inf")) or (whole and number != int(number)) \
                or (p.low is not None and number < p.low) or (p.high is not None and number > p.high):
            kind = "a whole number " if whole else ""
            raise ParameterError(f"{p.who} must be {kind}{p.bounds()}, got {value}.")
        out[name] = int(number) if whole else number
    return out


def resolve(**values):
    """The full parameter set of one run, checked: the defaults, the preset's values, then
    the given ones (None keeps the preset's). This dict is the report's ``parameters``."""
    checked = check(values)
    params = {p.name: p.default() if callable(p.default) else p.default
              for p in PARAMETERS if p.default is not None}
    params.update({k: v for k, v in checked.items() if v is not None})
    params.update({k: v for k, v in PRESETS[params["preset"]].items() if checked.get(k) is None})
    return params


# --- the command line --------------------------------------------------------------------

def add_arguments(parser):
    """The parameter options of the batch command, one per row with a flag."""
    group = parser.add_argument_group("parameters (default: each object's saved settings, else the preset's)")
    for p in CLI:
        if p.type is bool:
            group.add_argument(p.flag, dest=p.name, action="store_false", default=None, help=p.help())
        elif p.choices:
            group.add_argument(p.flag, dest=p.name, choices=[c[0] for c in p.choices], help=p.help())
        else:
            group.add_argument(p.flag, dest=p.name, type=p.type, metavar=p.metavar, help=p.help())
    return group


def given(args):
    """{name: value} of the parameter options set on the command line (the report's
    "overrides")."""
    return {p.name: getattr(args, p.name) for p in CLI if getattr(args, p.name, None) is not None}


def to_argv(values):
    """The command-line options that give `values` ({name: value}) back (for workers)."""
    argv = []
    for p in CLI:
        value = values.get(p.name)
        if value is None:
            continue
        if p.type is bool:
            if not value:
                argv.append(p.flag)
        else:
            argv += [p.flag, repr(value) if isinstance(value, float) else str(value)]
    return argv
