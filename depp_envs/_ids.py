"""Every depp_envs id, registered at import (interfaces.md §2). One block per env family."""

from depp_envs.core.registration import register

__all__ = ["register"]
