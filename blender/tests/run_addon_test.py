"""CTest driver of the headless Blender test: runs
    blender -b --factory-startup --python blender/tests/addon_test.py
and exits with its status, or with 77 (CTest SKIP_RETURN_CODE) and a message when Blender is not installed
(with 1 instead when FURROW_REQUIRE_BLENDER=1: the build was configured to require it)."""
import os
import shutil
import subprocess
import sys

blender = os.environ.get("FURROW_BLENDER") or shutil.which("blender")
if not blender:
    required = os.environ.get("FURROW_REQUIRE_BLENDER") == "1"
    print(("FAIL" if required else "SKIP") + ": blender is not installed (Debian package 'blender'; "
          "scripts/setup.sh installs it), so the add-on's headless test cannot run"
          + (" (FURROW_REQUIRE_BLENDER is on: scripts/test.sh found the package installed)" if required else ""))
    sys.exit(1 if required else 77)
script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "addon_test.py")
run = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script])
sys.exit(run.returncode)
