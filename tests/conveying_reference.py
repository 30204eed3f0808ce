"""An independent event-driven point-mass model of a particle on a vibrating deck, for the tests.

It shares no code with pneuvib: the same physics (stick, Coulomb slide,
flight, Newton restitution with a Coulomb impulse at landing), written as
ODEs integrated by scipy's DOP853 with event functions, where pneuvib's model
integrates every phase in closed form and solves for its events.
"""

from __future__ import annotations

import math

from scipy.integrate import solve_ivp

G = 9.81


class ReferenceParticle:
    """A particle on u_t = A_t cos(ωt + φ_t), u_n = A_n cos(ωt + φ_n), on a deck sloping by α."""

    def __init__(self, at, pt, an, pn, omega, slope, mu, e, bounce=1e-3):
        self.at, self.pt, self.an, self.pn, self.w = at, pt, an, pn, omega
        self.gt, self.gn = -G * math.sin(slope), -G * math.cos(slope)
        self.mu, self.e = mu, e
        self.threshold = max(bounce * an * omega, 1e-12)

    def acc_t(self, t):
        return -self.at * self.w**2 * math.cos(self.w * t + self.pt)

    def acc_n(self, t):
        return -self.an * self.w**2 * math.cos(self.w * t + self.pn)

    def vel_n(self, t):
        return -self.an * self.w * math.sin(self.w * t + self.pn)

    def normal(self, t):
        return self.acc_n(t) - self.gn

    def needed(self, t):
        return self.acc_t(t) - self.gt

    def mode_on_deck(self, t, w):
        if self.normal(t) < 0:
            return "flight"
        if w != 0.0:
            return "slide"
        return "stick" if abs(self.needed(t)) <= self.mu * self.normal(t) else "slide"

    def run(self, periods=60, average=30, start=0.0):
        """Mean relative tangential velocity over the last ``average`` periods, and the flight
        fraction, of the particle placed at rest on the deck at time ``start``."""
        period = 2 * math.pi / self.w
        t, xi, w, v = start, 0.0, 0.0, 0.0
        mode = self.mode_on_deck(start, 0.0)
        end = start + periods * period
        start_average = start + (periods - average) * period
        xi_start, flight = None, 0.0
        opts = dict(method="DOP853", rtol=1e-12, atol=1e-15, dense_output=True)

        def mark(sol):  # ξ at the start of the averaging window, read from the dense output
            nonlocal xi_start
            if xi_start is None and sol.t[0] <= start_average <= sol.t[-1]:
                xi_start = float(sol.sol(start_average)[0])

        while t < end:
            if mode == "stick" and xi_start is None and t >= start_average:
                xi_start = xi
            if mode == "stick":

                def takeoff(s, y):
                    return self.normal(s)

                takeoff.terminal, takeoff.direction = True, -1

                def slip(s, y):
                    return self.mu * self.normal(s) - abs(self.needed(s))

                slip.terminal, slip.direction = True, -1
                sol = solve_ivp(lambda s, y: [0.0], (t, end), [xi], events=[takeoff, slip], max_step=period / 64, **opts)
                mark(sol)
                if sol.status == 0:
                    t = end
                    break
                t = sol.t[-1]
                if sol.t_events[0].size:
                    mode, v = "flight", 0.0
                else:
                    mode, w = "slide", 0.0
                    direction = -math.copysign(1.0, self.needed(t))
                    self._sigma = direction
            elif mode == "slide":
                sigma = getattr(self, "_sigma", math.copysign(1.0, w) if w else 1.0)
                if w != 0.0:
                    sigma = math.copysign(1.0, w)

                def rhs(s, y, sigma=sigma):
                    return [y[1], self.gt - sigma * self.mu * self.normal(s) - self.acc_t(s)]

                def stop(s, y, sigma=sigma):
                    return sigma * y[1] if s > t + 1e-12 else 1.0

                stop.terminal, stop.direction = True, -1

                def takeoff(s, y):
                    return self.normal(s)

                takeoff.terminal, takeoff.direction = True, -1
                sol = solve_ivp(rhs, (t, end), [xi, w], events=[stop, takeoff], first_step=period * 1e-6, max_step=period / 64, **opts)
                mark(sol)
                t, xi, w = sol.t[-1], sol.y[0, -1], sol.y[1, -1]
                if sol.status == 0:
                    break
                if sol.t_events[1].size and (not sol.t_events[0].size or sol.t_events[1][0] <= sol.t_events[0][0]):
                    mode, v = "flight", 0.0
                else:
                    w = 0.0
                    mode = self.mode_on_deck(t, 0.0)
                    if mode == "slide":
                        self._sigma = -math.copysign(1.0, self.needed(t))
            else:  # flight: relative gap h, its rate v, tangential w

                def rhs(s, y):
                    return [y[1], self.gt - self.acc_t(s), y[3], self.gn - self.acc_n(s)]

                def land(s, y):
                    return y[2] if s > t + 1e-9 * period else 1.0

                land.terminal, land.direction = True, -1
                sol = solve_ivp(rhs, (t, end), [xi, w, 0.0, v], events=[land], first_step=period * 1e-6, max_step=period / 64, **opts)
                mark(sol)
                flight += sol.t[-1] - t
                t, xi, w, v = sol.t[-1], sol.y[0, -1], sol.y[1, -1], sol.y[3, -1]
                if sol.status == 0:
                    break
                impact = abs(v)
                limit = self.mu * (1 + self.e) * impact
                w = 0.0 if abs(w) <= limit else w - math.copysign(limit, w)
                if self.e * impact >= self.threshold:
                    mode, v = "flight", self.e * impact
                else:
                    mode, v = self.mode_on_deck(t, w), 0.0
                    if mode == "slide" and w == 0.0:
                        self._sigma = -math.copysign(1.0, self.needed(t))
        if xi_start is None:  # it stuck from before the window to the end
            return 0.0, flight / (end - start)
        return (xi - xi_start) / (end - start_average), flight / (end - start)
