"""A third-party attack FMU written with pythonfmu (as the authors' UniFMU
Python Attack FMU): output = input + attack_value once the accumulated time
reaches attack_time (the authors' permanent attack), one step late.

`fail_at` > 0 makes fmi2DoStep fail from that time on (to test error paths)."""

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class PyAttack(Fmi2Slave):
    author = "platoon tests"
    description = "Python attack FMU (pythonfmu)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.input = 0.0
        self.output = 0.0
        self.attack_time = 10.0
        self.attack_value = 0.0
        self.step_size = 0.1
        self.fail_at = 0.0
        self.tau = 0.0
        self.register_variable(Real("input", causality=Fmi2Causality.input))
        self.register_variable(Real("output", causality=Fmi2Causality.output))
        for name in ("attack_time", "attack_value", "step_size", "fail_at"):
            self.register_variable(
                Real(name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable)
            )

    def do_step(self, current_time, step_size):
        if self.fail_at > 0 and current_time >= self.fail_at:
            raise RuntimeError(f"PyAttack: asked to fail at t = {current_time}")
        active = self.tau >= self.attack_time
        self.tau += self.step_size
        self.output = self.input + self.attack_value if active else self.input
        return True
