"""inchworm_mj: MuJoCo model of an SMA-spring-driven, inchworm-inspired soft crawling robot."""

__version__ = "0.1.0"
