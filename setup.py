"""The compiled kernels; everything else about the package is in pyproject.toml.

skeleton_core/native/_ckernels.c is C with OpenMP, so installing from source needs a
C compiler with OpenMP (gcc, or clang with libomp).
"""

from setuptools import Extension, setup

setup(
    ext_modules=[
        Extension(
            "skeleton_core.native._ckernels",
            sources=["skeleton_core/native/_ckernels.c"],
            # -ffp-contract=fast: fused multiply-adds where the CPU has them (-std=c11
            # alone turns them off). -Wno-psabi: the 4-wide vectors cross no public ABI.
            extra_compile_args=[
                "-O3",
                "-std=c11",
                "-ffp-contract=fast",
                "-fno-math-errno",
                "-fopenmp",
                "-Wno-psabi",
            ],
            extra_link_args=["-fopenmp"],
        )
    ]
)
