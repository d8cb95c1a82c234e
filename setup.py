"""The wheel carries the kernels of a first command already compiled (see ``losca.precompile``).

Everything else about the build is in pyproject.toml. The step never fails the build: without it the
kernels compile at their first call instead.
"""

import os
import subprocess
import sys

from setuptools import setup
from setuptools.command.build_py import build_py


class BuildPyPrecompiled(build_py):
    def run(self):
        super().run()
        if self.editable_mode:
            return
        path = [os.path.abspath(self.build_lib), *filter(None, [os.environ.get("PYTHONPATH")])]
        env = dict(os.environ, PYTHONPATH=os.pathsep.join(path))
        try:
            status = subprocess.run([sys.executable, "-m", "losca.precompile", "--ship"], env=env).returncode
        except OSError as error:
            status = error
        if status != 0:
            print(f"losca: kernels not compiled ahead ({status}); they compile at their first call", file=sys.stderr)


setup(cmdclass={"build_py": BuildPyPrecompiled})
