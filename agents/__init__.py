"""Learned residual policies on top of Design 1 (stable-baselines3)."""

from __future__ import annotations

__all__: list[str] = []
