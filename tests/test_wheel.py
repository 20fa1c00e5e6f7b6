"""The wheel installs and runs outside the source tree: package data
(the worlds) ships, and no command writes into the package."""

import json
import os
import site
import subprocess
import sys
import venv

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_wheel_in_a_fresh_venv_plans(tmp_path):
    wheels = tmp_path / "wheels"
    # pip builds in an isolated environment (setuptools from the registry).
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "-w", str(wheels),
                    ROOT], check=True)
    (whl,) = list(wheels.glob("rotorloss_drake-*.whl"))
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    py = env_dir / "bin" / "python"
    # The dependencies (drake, numpy, ...) come from this interpreter's
    # site-packages through a .pth file, so nothing is downloaded; the
    # package itself only from the wheel.
    purelib = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()"
                              "['purelib'])"], check=True, capture_output=True,
                             text=True).stdout.strip()
    deps = [p for p in site.getsitepackages() if "site-packages" in p]
    with open(os.path.join(purelib, "_deps.pth"), "w") as f:
        f.write("\n".join(deps) + "\n")
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--no-index", str(whl)],
                   check=True)
    work = tmp_path / "elsewhere"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    out = subprocess.run([str(env_dir / "bin" / "rotorloss"), "plan", "--failed", "4", "--seed",
                          "0", "--json"], cwd=work, env=env, capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    r = json.loads(out.stdout)
    assert r["success"] and r["world"]["pillars"]  # the default world came from the wheel
    where = subprocess.run([str(py), "-c", "import rotorloss_drake; print(rotorloss_drake."
                            "__file__)"], cwd=work, env=env, check=True, capture_output=True,
                           text=True).stdout
    assert str(env_dir) in where  # the installed copy ran, not the source tree
    # The diagrams command writes where it is told (default ./diagrams), not
    # into the installed package.
    out = subprocess.run([str(env_dir / "bin" / "rotorloss"), "diagrams", "--json"], cwd=work,
                         env=env, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert all(f.startswith("diagrams") for f in json.loads(out.stdout)["files"])
    assert (work / "diagrams" / "closed_loop_nominal.dot").exists()
