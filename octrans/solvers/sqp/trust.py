"""The box trust region on the (scaled) step and the proximal term ``1/2 mu |d|^2`` of the QP."""
from __future__ import annotations

#: the radius stays within [RADIUS_MIN, RADIUS_MAX]; a full step at least EDGE of the radius
#: doubles it
RADIUS_MIN, RADIUS_MAX, EDGE = 1e-6, 1e6, 0.9
#: the proximal weight: large far from a solution (1 at the start), x0.1 after each full step down
#: to MU_MIN, x10 after a step shorter than SHORT up to MU_MAX
MU_START, MU_MIN, MU_MAX, SHORT = 1.0, 1e-12, 1e8, 0.1


class TrustBox:
    """``|d|_inf <= radius`` on the QP's step, and the proximal weight ``mu``."""

    def __init__(self, radius: float):
        self.radius0 = self.radius = radius
        self.mu = MU_START

    def after_search(self, accepted: bool, alpha: float, alpha_max: float, dnorm: float):
        """Grow after full steps at the edge, shrink to the step taken after short ones."""
        if accepted and alpha >= alpha_max:
            self.mu = max(self.mu * 0.1, MU_MIN)
            if dnorm >= EDGE * self.radius:
                self.radius = min(2.0 * self.radius, RADIUS_MAX)
        elif accepted:
            self.radius = max(alpha * dnorm, RADIUS_MIN)
            if alpha < SHORT:
                self.mu = min(self.mu * 10.0, MU_MAX)

    def reset(self):
        """The first radius and proximal weight again (after a restoration phase moved the point)."""
        self.radius, self.mu = self.radius0, MU_START

    def shrink(self, dnorm: float) -> bool:
        """After a failed line search: a smaller model region to retry in; False at the smallest."""
        if self.radius <= RADIUS_MIN:
            return False
        self.radius = max(0.1 * min(self.radius, dnorm), RADIUS_MIN)
        return True
