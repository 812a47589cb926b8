"""CTest driver of the headless Blender test: runs
    blender -b --factory-startup --python blender/tests/addon_test.py
and exits with its status, or with 77 (CTest SKIP_RETURN_CODE) and a message when Blender is not installed."""
import os
import shutil
import subprocess
import sys

blender = os.environ.get("FURROW_BLENDER") or shutil.which("blender")
if not blender:
    print("SKIP: blender is not installed (Debian package 'blender'; scripts/setup.sh installs it), "
          "so the add-on's headless test cannot run")
    sys.exit(77)
script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "addon_test.py")
run = subprocess.run([blender, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script])
sys.exit(run.returncode)
