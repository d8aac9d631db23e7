"""The results folder: `results/<device>/<suite>.json`, the canonical run of each suite on each
device, and `results/archive/` (gzipped JSON: older runs, partial runs, bases, variants, census);
a device folder's other files (a run with --filter or --tag, a run cut short) count as archive."""

import glob
import os

from .results import ResultFile, load

ARCHIVE = "archive"


def is_whole(result):
    """A run that measured its suite whole: no filter, not cut short, something measured."""
    return bool(result.rows) and not result.filtered and not result.incomplete


def pick_canonical(results):
    """Of result files, the canonical one of each (suite, device): the newest whole run.
    Returns {(suite, device slug): ResultFile}."""
    best = {}
    for result in results:
        if not result.is_benchmark or not is_whole(result):
            continue
        key = (result.suite, result.device_slug)
        if key not in best or (result.date, result.path) > (best[key].date, best[key].path):
            best[key] = result
    return best


def canonical_path(results_dir, suite, device):
    return os.path.join(results_dir, device, f"{suite}.json")


def archive_path(results_dir, old_path, old_results_dir):
    """Where an archived file goes: its folder under results/ kept under archive/, name + .gz."""
    rel = os.path.relpath(old_path, old_results_dir)
    return os.path.join(results_dir, ARCHIVE, rel + ("" if rel.endswith(".gz") else ".gz"))


class Store:
    """Every result file of a results folder, canonical and archived, by path relative to it."""

    def __init__(self, results_dir):
        self.results_dir = results_dir
        self.files = {}  # relative path -> ResultFile
        self.canonical = {}  # (suite, device) -> ResultFile
        for path in sorted(glob.glob(os.path.join(results_dir, "**", "*.json*"), recursive=True)):
            if not os.path.isfile(path) or not (
                path.endswith(".json") or path.endswith(".gz") or path.endswith(".incomplete")
            ):
                continue
            rel = os.path.relpath(path, results_dir)
            try:
                result = load(path)
            except (ValueError, OSError) as e:
                raise SystemExit(f"{path}: not a result file ({e})") from e
            self.files[rel] = result
            parts = rel.split(os.sep)
            if len(parts) == 2 and parts[0] != ARCHIVE and parts[1] == f"{result.suite}.json":
                self.canonical[(result.suite, parts[0])] = result

    def rel(self, result):
        return os.path.relpath(result.path, self.results_dir)

    def is_canonical(self, result):
        return any(r is result for r in self.canonical.values())

    def get(self, rel):
        """A file by its path under results/ ('archive/x.json.gz'); None where it is absent."""
        return self.files.get(rel.replace("/", os.sep))

    def suite(self, suite, device):
        return self.canonical.get((suite, device))

    def page_name(self, result):
        """The name of a file's page under report/files/: 'nvidia-h100-80gb-hbm3-narrow' for a
        canonical file, the archive's path with dashes for the others."""
        rel = self.rel(result)
        parts = rel.split(os.sep)
        if self.is_canonical(result):
            return f"{parts[0]}-{result.suite}"
        if parts[0] == ARCHIVE:
            parts = parts[1:]
        name = parts[-1][:-3] if parts[-1].endswith(".gz") else parts[-1]
        # x.json.incomplete.gz -> x-incomplete; narrow.json.incomplete -> narrow-incomplete
        return "-".join(parts[:-1] + [name.replace(".json", "").replace(".", "-")])

    def archived(self):
        return [r for rel, r in sorted(self.files.items()) if not self.is_canonical(r)]

    def benchmark_files(self):
        return [r for r in self.files.values() if r.is_benchmark]


__all__ = ["ARCHIVE", "ResultFile", "Store", "archive_path", "canonical_path", "is_whole", "pick_canonical"]
