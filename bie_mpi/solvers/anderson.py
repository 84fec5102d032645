"""Anderson mixing of the friction loop's fixed-point map (solvers.friction)."""
import numpy as np


class Anderson:
    """Anderson mixing (type II) of a fixed-point map z ↦ z + f(z) of real iterates (the loop's time samples),
    memory m (0 = plain iteration):
    z ← z + f − Σ_i c_i (Δz_i + Δf_i), c = argmin ‖f − Σ_i c_i Δf_i‖, from the normal equations
    G c = (Δf_i·f) with the Gram matrix G_ij = Δf_i·Δf_j kept from step to step (one new row per step:
    O(n m) work instead of an n × m least squares; G solved by the SVD least squares, so a nearly
    dependent history is cut off, not amplified). The history (Δf_i and Δz_i + Δf_i) lives in two (m, n)
    arrays written cyclically, the oldest overwritten (the least squares does not depend on the order of
    its columns): the Gram row, the normal equations' right-hand side and the update are one product each."""

    def __init__(self, m):
        self.m = m
        self.df = self.dzf = None
        self.restart()

    def step(self, z, f):
        if self.m == 0:
            return z + f
        zf, ff = z.reshape(-1), f.reshape(-1)
        if self.last is not None:
            if self.df is None or self.df.shape[1] != zf.size:
                self.df, self.dzf = np.empty((self.m, zf.size)), np.empty((self.m, zf.size))
            j = self.next
            np.subtract(ff, self.last[1], out=self.df[j])
            np.add(zf - self.last[0], self.df[j], out=self.dzf[j])
            self.used = min(self.used + 1, self.m)
            self.gram[j, :self.used] = self.gram[:self.used, j] = self.df[:self.used] @ self.df[j]
            self.next = (j + 1) % self.m
        self.last = (zf, ff)
        if not self.used:
            return z + f
        n = self.used
        c = np.linalg.lstsq(self.gram[:n, :n], self.df[:n] @ ff, rcond=None)[0]
        return (zf + ff - c @ self.dzf[:n]).reshape(z.shape)

    def safe_step(self, z, f):
        """The next iterate; a failed least-squares mix (LinAlgError) restarts the history with a plain step."""
        try:
            return self.step(z, f)
        except np.linalg.LinAlgError:
            self.restart()
            return z + f

    def restart(self):
        self.gram, self.used, self.next, self.last = np.zeros((self.m, self.m)), 0, 0, None
