"""A controller passed through, for tests that watch or count what it does step by step."""


class WrappedController:
    """Passes ``controller`` through (its name, ICP target, status and reset); a subclass adds to
    ``__call__`` or ``reset`` what it watches."""

    def __init__(self, controller):
        self.controller = controller
        self.name, self.icp_desired = controller.name, controller.icp_desired

    @property
    def status(self):
        return self.controller.status

    def reset(self):
        self.controller.reset()

    def __call__(self, q, v, foot=None, torque=None):
        return self.controller(q, v, foot, torque)
