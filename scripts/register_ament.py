"""Register gnc_nodes in the ament index of a prefix (the virtualenv).

`ros2 run` / `ros2 pkg executables` find a package through the marker
<prefix>/share/ament_index/resource_index/packages/<name> and its executables in
<prefix>/lib/<name>/. An editable pip install only creates bin/ scripts, so this writes
the marker, share/gnc_nodes/package.xml and one small launcher per node in lib/gnc_nodes.
"""
import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from setup_nodes import NODES  # noqa: E402


def main(prefix: str) -> None:
    prefix = Path(prefix)
    marker = prefix / "share/ament_index/resource_index/packages/gnc_nodes"
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.write_text("")
    share = prefix / "share/gnc_nodes"
    share.mkdir(parents=True, exist_ok=True)
    shutil.copy(ROOT / "package.xml", share / "package.xml")
    lib = prefix / "lib/gnc_nodes"
    lib.mkdir(parents=True, exist_ok=True)
    python = prefix / "bin/python"
    for node in NODES:
        exe = lib / node
        exe.write_text(f"#!{python}\nfrom gnc_nodes.nodes.{node} import main\nmain()\n")
        exe.chmod(0o755)


if __name__ == "__main__":
    main(sys.argv[1])
