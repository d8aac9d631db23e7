"""Names: the old names of old result files mapped to today's, the options' defaults where a file
does not declare them, and how a changed option reads in a row's label."""

import re

# Old names in old result files, and the names the report gives them.
SUITES = {"seed": "cuda-port"}
STRATEGIES = {"gpu-merge-seed": "gpu-merge-port"}

# The keys of a benchmark case's name that are not options.
NAME_FIELDS = {"scene", "N", "T", "broad", "narrow", "precision", "reference", "ranks", "iterations"}

# Old case names' keys that differ from their option's name (strategies/options.hpp: case_key).
CASE_KEYS = {"layout": "triangle-layout", "registers": "register-cap", "block": "block-size"}

# The `params` that are not options of a strategy: the case's sizes and strategies.
PARAM_FIELDS = {
    "suite",
    "scene",
    "objects",
    "triangles",
    "frames",
    "largest_mesh",
    "broad",
    "narrow",
    "precision",
    "reference",
    "ranks",
    # A Python peer's facts (bench/peers): what ran, not an option chosen.
    "peer",
    "peer_version",
    "peer_device",
}

# Defaults of the options old files name without declaring them, and of the options every strategy
# shares (the context's `strategies` declares only each strategy's own).
DEFAULTS = {
    "static": "on",
    "model": "off",
    "bounds": "cube",
    "tri-test": "sat",
    "frame": "object",
    "block-size": "256",
    "graphs": "on",
    "chain": "on",
    "motion": "replay",
    "sweep-axis": "-1",
    "sweep-threads": "auto",
    "one-block": "off",
    "stack-depth": "32",
    "triangle-layout": "auto",
    "register-cap": "auto",
}

# The order changed options take in a label (the labels of old reports); others follow by name.
LABEL_ORDER = ["graphs", "chain", "motion", "triangle-layout", "register-cap", "sweep-threads", "one-block", "tri-test"]

MOTION_LABELS = {
    "replay": " (poses replayed from the host)",
    "device": " (motion on the device)",
    "resident": " (poses resident on the device, the step untimed)",
}
SWEEP_THREADS = {"auto": " (auto's sweep threads)", "1": " (a thread a sweep)", "5": " (a thread a sweep column)"}


def suite(name):
    return SUITES.get(name, name)


def strategy(name):
    return STRATEGIES.get(name, name)


def option_of_case_key(key):
    return CASE_KEYS.get(key, key)


def describe(name, value):
    """How one option that differs from its default reads in a label: ' (layout warp)'."""
    if name == "graphs":
        return f" (graphs {value})"
    if name == "chain":
        return " (unchained)" if value == "off" else " (chained)"
    if name == "motion":
        return MOTION_LABELS.get(value, f" (motion {value})")
    if name == "triangle-layout":
        return f" (layout {value})"
    if name == "register-cap":
        # An explicit 0 (no cap) is not auto's default: the two must not read alike.
        return {"0": " (no register cap)", "auto": " (auto's register cap)"}.get(value, f" (at most {value} registers)")
    if name == "sweep-threads":
        return SWEEP_THREADS.get(value, f" ({value} threads a sweep)")
    if name == "one-block":
        return " (one block)" if value == "on" else " (one block off)"
    if name == "tri-test":
        return " (Moller's test)" if value == "moller" else f" (tri-test {value})"
    if name == "block-size":
        return f" (block {value})"
    if name == "bounds":
        return f" ({value} bounds)"
    return f" ({name} {value})"


def threads_label(threads):
    """A CPU row's threads in its label: ' (1 thread)', ' (16 threads)'."""
    return " (1 thread)" if threads == 1 else f" ({threads} threads)"


def label_order(option_names):
    known = [n for n in LABEL_ORDER if n in option_names]
    return known + sorted(n for n in option_names if n not in LABEL_ORDER)


_TEXT = [
    (re.compile(r"\bgpu-merge-seed\b"), "gpu-merge-port"),
    (re.compile(r"(^|[\s`'(|^])seed/"), r"\1cuda-port/"),
    (re.compile(r"\b[Tt]he seed's\b"), "the earlier CUDA port's"),
    (re.compile(r"\b[Tt]he seed\b"), "the earlier CUDA port"),
    (re.compile(r"\bseed's\b"), "the earlier CUDA port's"),
]


def modern_text(text):
    """Text from an old file (a suite's description, a skipped case's name) in today's names."""
    for pattern, replacement in _TEXT:
        text = pattern.sub(replacement, text)
    return text
