"""The demo as a new user meets it: the bundled samples, a wheel installed in a fresh venv, any folder."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path


ROOT = Path(__file__).resolve().parents[1]
BUNDLED = ROOT / "meshmap" / "samples" / "apartment"


def test_make_samples_regenerates_the_bundled_samples_byte_for_byte(tmp_path):
    """Every file byte for byte, but the truth's floats to 1e-12: the scan's bend axis is a PCA eigenvector,
    whose last bit differs between numpy's LAPACK builds (numpy 2.4 against the one the samples were made with)."""
    import numpy as np

    spec = importlib.util.spec_from_file_location("make_samples", ROOT / "samples" / "make_samples.py")
    make_samples = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_samples)
    assert make_samples.main(tmp_path) == 0
    made = sorted(p.name for p in tmp_path.iterdir())
    assert made == sorted(p.name for p in BUNDLED.iterdir())
    for name in made:
        if name.endswith(".npz"):
            new, old = np.load(tmp_path / name), np.load(BUNDLED / name)
            assert new.files == old.files, name
            for key in new.files:
                assert new[key].shape == old[key].shape, f"{name}: {key}"
                assert (np.allclose(new[key], old[key], rtol=0, atol=1e-12) if new[key].dtype.kind == "f"
                        else np.array_equal(new[key], old[key])), f"{name}: {key}"
        else:
            assert (tmp_path / name).read_bytes() == (BUNDLED / name).read_bytes(), name


def _site_packages() -> list[str]:
    """This interpreter's site-packages (a venv's and, with --system-site-packages, the base's)."""
    return [p for p in sys.path if Path(p).name in ("site-packages", "dist-packages")]


def test_demo_runs_from_a_wheel_in_an_empty_folder(tmp_path):
    """Build the wheel from a copy of the source, install it alone into a new venv, run the demo elsewhere."""
    source = tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=shutil.ignore_patterns(".git", "build", "dist", "*.egg-info", "__pycache__",
                                                                ".pytest_cache", "meshmap-demo", "out"))
    wheels = tmp_path / "wheels"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--quiet", "--no-deps",
                    "-w", str(wheels), str(source)], check=True, cwd=tmp_path)
    wheel, = wheels.glob("meshmap-*.whl")

    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    python = venv / "bin" / "python"
    # the heavy dependencies come from this environment, appended after the new venv's own site-packages
    own = subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         check=True, capture_output=True, text=True).stdout.strip()
    (Path(own) / "dependencies.pth").write_text("\n".join(_site_packages()) + "\n")
    subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--quiet", "--no-deps",
                    str(wheel)], check=True)

    empty = tmp_path / "elsewhere"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    where = subprocess.run([str(python), "-c", "import meshmap; print(meshmap.__file__)"], cwd=empty, env=env,
                           check=True, capture_output=True, text=True).stdout
    assert Path(where).resolve().is_relative_to(venv.resolve()), where  # meshmap from the wheel, not the checkout
    run = subprocess.run([str(venv / "bin" / "meshmap"), "demo", "-q"], cwd=empty, env=env, capture_output=True,
                         text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    out = empty / "meshmap-demo"
    summary = json.loads((out / "apartment_labeled.json").read_text())
    assert summary["verdict"] == "accepted"
    assert {"hall", "living room", "kitchen", "bedroom 1"} <= {r["name"] for r in summary["legend"]}
    assert (out / "apartment_labeled.ply").stat().st_size > 1_000_000
    assert "three.js 0.187.0" in (out / "apartment_labeled.html").read_text()  # the page's parts came along
