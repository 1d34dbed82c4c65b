"""The SQP's per-iteration history (``stats["history"]``) and its ``verbose`` lines."""
from __future__ import annotations

import sys

HISTORY_KEYS = ("obj", "inf_pr", "inf_du", "compl", "alpha", "merit", "qp_status", "qp_iter", "qp_polished",
                "hessian")


class IterationLog:
    def __init__(self, verbose: bool, out=sys.stdout):
        self.verbose, self.out = verbose, out
        self.history: dict[str, list] = {k: [] for k in HISTORY_KEYS}

    def header(self, objective_scale: float = 1.0, scaled_rows: int = 0):
        if not self.verbose:
            return
        if objective_scale != 1.0:
            print(f"objective scaled by {objective_scale:.3g} (its gradient at the guess to max_gradient); "
                  "the objective and residuals below are the scaled problem's", file=self.out)
        if scaled_rows:
            print(f"{scaled_rows} constraint rows scaled (their gradients at the guess to max_constraint_gradient); "
                  "inf_pr below is the scaled problem's", file=self.out)
        print(" iter     objective     inf_pr    inf_du     compl    |d|      alpha   merit        "
              "qp(status,iters)  polish  hessian", file=self.out, flush=True)

    def record(self, it, alpha, merit, qp, hessian: str):
        values = (it.f, it.kkt.primal, it.kkt.stationarity, it.kkt.complementarity, alpha, merit,
                  qp.status if qp else "", qp.iterations if qp else 0, bool(qp and qp.polished), hessian)
        for key, value in zip(HISTORY_KEYS, values):
            self.history[key].append(value)

    def unpolished(self, last: int) -> int:
        """How many of the last ``last`` iterations' QPs were not finished by an active-set
        polish or face step (their solutions OSQP's alone, accurate to its tolerance only)."""
        return sum(not polished for polished in self.history["qp_polished"][-last:])

    def final(self, k, it, penalty_term: float):
        """The line of the point returned as converged."""
        self.record(it, 0.0, it.f + penalty_term, None, "")
        self.line(k, it, 0.0, 0.0, it.f + penalty_term, "", "", "-")

    def iteration(self, k, it, step, alpha, penalty_term: float, run):
        mod = step.modification
        self.record(it, alpha, it.f + penalty_term, step.qp, str(mod))
        if not self.verbose:
            return
        qp = step.qp
        note = f"{mod} mu={run.trust.mu:.0e} R={run.trust.radius:.0e}"
        if "face_delta" in qp.info:
            note += f" face({'primal, ' if qp.info.get('primal') else ''}delta={qp.info['face_delta']:.0e})"
        if run.barrier.on:
            note += f" barrier={run.barrier.mu:.0e}"
        note += " elastic" if step.elastic else ""
        self.line(k, it, step.norm, alpha, it.f + penalty_term, f"{qp.status[:12]:>12s},{qp.iterations:5d}",
                  "yes" if qp.polished else "no", note)

    def line(self, k, it, dnorm, alpha, merit, qp_text, polished, note):
        if self.verbose:
            kkt = it.kkt
            print(f"{k:5d}  {it.f:+.8e}  {kkt.primal:8.2e}  {kkt.stationarity:8.2e}  {kkt.complementarity:8.2e}"
                  f"  {dnorm:8.2e}  {alpha:7.1e}  {merit:+.6e}  {qp_text or ' ' * 18}  {polished:>6s}  {note}",
                  file=self.out, flush=True)
