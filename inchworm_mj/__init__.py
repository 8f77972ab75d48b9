"""inchworm_mj: MuJoCo model of an SMA-spring-driven, inchworm-inspired soft crawling robot."""

__version__ = "0.1.0"

from inchworm_mj import glbackend as _glbackend  # noqa: E402,F401  (must run before anything imports mujoco)
