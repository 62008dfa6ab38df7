"""An arm on its own, as arrays: the public API over one arm file (``telesurg.arms.load``).

::

    import telesurg.arms
    arm = telesurg.arms.load("panda")           # or "psm", "mtm", "planar2", "path/to/arm.xml"
    arm.n, arm.joint_names
    Y = arm.regressor(q, dq, dq_r, ddq_r)       # (n, p): Y theta = M q''_r + C(q, q') q'_r + G
    Y @ arm.theta()                             # the arm file's own inertial parameters
    arm.mass_matrix(q), arm.bias(q, dq), arm.gravity_torque(q)
    position, quaternion = arm.tip_pose(q)      # in the arm file's frame (its mount), quaternion w, x, y, z
    J = arm.tip_jacobian(q)                     # (6, n): linear rows, then angular (world axes)

Everything is computed by MuJoCo on the arm's own compiled model, except the
regressor and G(q; theta), which are telesurg.arms.chain's kernels -- the same
functions the engines run each step -- over that model's kinematics.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from telesurg.arms import chain
from telesurg.arms.mjcf import ArmStructure, check_arm_file, read_spec


class Arm:
    """One arm file compiled alone, gravity ``gravity`` m/s^2 along -z.

    Made by :func:`telesurg.arms.load`. Every method takes joint vectors of n entries in MuJoCo's
    dof order (a hinge's in rad, rad/s, N m; a slide's in m, m/s, N) and returns new arrays.

    Parameters
    ----------
    name : str
        The arm's name (a shipped arm's, else its file's stem).
    path : pathlib.Path
        Its MJCF arm file, checked by :func:`telesurg.arms.mjcf.check_arm_file`.
    gravity : float, default 9.81
        The gravitational acceleration, m/s^2, along -z.
    spec : mujoco.MjSpec, optional
        The file already read as a spec (planar2's, with its masses and lengths written in);
        default: read from ``path``.

    Raises
    ------
    telesurg.arms.mjcf.ArmFileError
        The file is not an arm file MuJoCo reads (the message says why).
    """

    def __init__(self, name: str, path: Path, *, gravity: float = 9.81, spec: mujoco.MjSpec | None = None) -> None:
        self.name = name
        self.path = Path(path)
        self.file = check_arm_file(self.path)
        spec = spec if spec is not None else read_spec(self.path)
        spec.option.gravity = [0.0, 0.0, -gravity]
        for key in list(spec.keys):
            spec.delete(key)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.structure = ArmStructure.of(self.model, "", self.file.root, self.file.root_offset)
        self._params = self.structure.pack(1.0, 3, self.structure.tip_body, [])
        self._work = [0.0] * chain.workspace_size(self.n)

    # -- what it is ---------------------------------------------------------------------------
    @property
    def n(self) -> int:
        """The number of joints (each a hinge or a slide, one motor each).

        Returns
        -------
        int
            n, the length of every joint vector.
        """
        return self.structure.n

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints' names, in MuJoCo's dof order (the order of every joint vector).

        Returns
        -------
        tuple of str
            n names.
        """
        return self.structure.joint_names

    @property
    def joint_ranges(self) -> np.ndarray:
        """(n, 2) joint limits (rad or m); -inf, inf where unlimited.

        Returns
        -------
        numpy.ndarray
            (n, 2): each joint's lower and upper limit.
        """
        return np.asarray(self.structure.ranges, dtype=float)

    @property
    def torque_limits(self) -> np.ndarray:
        """(n,) the motors' torque (force) limits, N m (N); inf where none.

        Each is the tightest of the motor's ctrlrange times its gear, its forcerange and its joint's
        actuatorfrcrange (MODELS.md section 7); a law's torque is clipped to it.

        Returns
        -------
        numpy.ndarray
            (n,) limits on the magnitude of each joint's torque.
        """
        return np.asarray(self.structure.limits, dtype=float)

    @property
    def home(self) -> np.ndarray:
        """The arm file's home pose: its keyframe ``home``, else every joint at 0 clipped into its range.

        Returns
        -------
        numpy.ndarray
            (n,) joint positions, rad (m for a slide): a run's q0 unless the scenario sets one.
        """
        return np.asarray(self.file.home, dtype=float)

    @property
    def bodies(self) -> tuple[str, ...]:
        """The moving bodies theta parameterises, in order (10 parameters each, then n armatures).

        Returns
        -------
        tuple of str
            The bodies' names in the model's body order.
        """
        return tuple(self.model.body(b).name for b in self.structure.bodies)

    def theta(self) -> np.ndarray:
        """The arm file's inertial parameters: per moving body [m, m c, I_xx, I_xy, I_yy, I_xz, I_yz,
        I_zz] in its own frame (I about its origin), then each joint's armature (kg, kg m, kg m^2).

        MODELS.md section 7 (Pinocchio's order). planar2's too are these (its two links as
        bodies), not the paper's three (telesurg.dynamics).

        Returns
        -------
        numpy.ndarray
            (p,) with p = 10 len(bodies) + n.
        """
        return np.asarray(self.structure.theta, dtype=float)

    # -- state -------------------------------------------------------------------------------
    def _at(self, q, dq=None) -> None:
        q = self._vector(q, "q")
        self.data.qpos[:] = q
        self.data.qvel[:] = 0.0 if dq is None else self._vector(dq, "dq")
        mujoco.mj_forward(self.model, self.data)

    def _vector(self, value, name: str) -> np.ndarray:
        v = np.asarray(value, dtype=float).reshape(-1)
        if v.shape != (self.n,):
            raise ValueError(f"{name}: expected {self.n} entries for {self.name}, got {v.size}")
        return v

    def _kernel_inputs(self):
        d = self.data
        return (d.xaxis.ravel().tolist(), d.xanchor.ravel().tolist(), d.xpos.ravel().tolist(),
                d.xmat.ravel().tolist())

    # -- dynamics ------------------------------------------------------------------------------
    def mass_matrix(self, q) -> np.ndarray:
        """M(q), (n, n), MuJoCo's (mj_fullM), armature included.

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).

        Returns
        -------
        numpy.ndarray
            (n, n) joint-space mass matrix, kg m^2 (kg for a slide).

        Raises
        ------
        ValueError
            ``q`` does not have n entries.
        """
        self._at(q)
        out = np.zeros((self.n, self.n))
        mujoco.mj_fullM(self.model, self.data, out)
        return out

    def bias(self, q, dq) -> np.ndarray:
        """C(q, q') q' + G(q), (n,), MuJoCo's qfrc_bias.

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).
        dq : array_like
            (n,) joint velocities, rad/s (m/s).

        Returns
        -------
        numpy.ndarray
            (n,) Coriolis, centrifugal and gravity torques, N m (N for a slide).

        Raises
        ------
        ValueError
            ``q`` or ``dq`` does not have n entries.
        """
        self._at(q, dq)
        return self.data.qfrc_bias.copy()

    def inverse_dynamics(self, q, dq, dq_r, ddq_r, theta=None) -> np.ndarray:
        """Y(q, q', q'_r, q''_r) theta (n,), by the kernel the engines run (theta: the file's by default).

        The Slotine-Li inverse dynamics M(q) q''_r + C(q, q') q'_r + G(q) of MODELS.md section 7,
        evaluated with the parameters ``theta`` (telesurg.arms.chain.inverse_dynamics).

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).
        dq : array_like
            (n,) joint velocities q', rad/s (m/s).
        dq_r : array_like
            (n,) reference velocities q'_r, rad/s (m/s).
        ddq_r : array_like
            (n,) reference accelerations q''_r, rad/s^2 (m/s^2).
        theta : array_like, optional
            (p,) inertial parameters in :meth:`theta`'s order; default: the file's own.

        Returns
        -------
        numpy.ndarray
            (n,) joint torques, N m (N for a slide).

        Raises
        ------
        ValueError
            A vector of the wrong length.
        """
        self._at(q)
        theta = self.theta() if theta is None else np.asarray(theta, dtype=float)
        if theta.shape != (self.structure.p,):
            raise ValueError(f"theta: expected {self.structure.p} entries for {self.name}, got {theta.size}")
        xaxis, xanchor, xpos, xmat = self._kernel_inputs()
        n = self.n
        Q = [*self._vector(dq, "dq"), *self._vector(dq_r, "dq_r"), *self._vector(ddq_r, "ddq_r"), *[0.0] * n,
             *[0.0] * n]
        chain.motion_axes(self._params, 0, self._work, 0, xaxis, xanchor)
        chain.inverse_dynamics(self._params, 0, self._work, 0, xpos, xmat, Q, 0, n, 2 * n, 3 * n,
                               theta.tolist(), 0, 4 * n, [0.0], 0, False)
        return np.asarray(Q[4 * n:5 * n])

    def regressor(self, q, dq, dq_r, ddq_r) -> np.ndarray:
        """Y(q, q', q'_r, q''_r), (n, p), with Y theta = M(q) q''_r + C(q, q') q'_r + G(q).

        C is the Christoffel-consistent factorization (M' - 2C skew-symmetric); row i is Y^T e_i,
        the kernel's gradient against a unit joint vector (the product the adaptive law makes).
        MODELS.md section 7, "The Slotine-Li regressor".

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).
        dq : array_like
            (n,) joint velocities q', rad/s (m/s).
        dq_r : array_like
            (n,) reference velocities q'_r, rad/s (m/s).
        ddq_r : array_like
            (n,) reference accelerations q''_r, rad/s^2 (m/s^2).

        Returns
        -------
        numpy.ndarray
            (n, p) regressor: ``Y @ arm.theta()`` is :meth:`inverse_dynamics` (N m, N for a slide).

        Raises
        ------
        ValueError
            A vector of the wrong length.
        """
        self._at(q)
        xaxis, xanchor, xpos, xmat = self._kernel_inputs()
        n, p = self.n, self.structure.p
        dq, dq_r, ddq_r = self._vector(dq, "dq"), self._vector(dq_r, "dq_r"), self._vector(ddq_r, "ddq_r")
        chain.motion_axes(self._params, 0, self._work, 0, xaxis, xanchor)
        zeros = [0.0] * p
        out = np.zeros((n, p))
        for i in range(n):
            unit = [0.0] * n
            unit[i] = 1.0
            Q = [*dq, *dq_r, *ddq_r, *unit, *[0.0] * n]
            row = [0.0] * p
            chain.inverse_dynamics(self._params, 0, self._work, 0, xpos, xmat, Q, 0, n, 2 * n, 3 * n, zeros, 0,
                                   4 * n, row, 0, True)
            out[i] = row
        return out

    def gravity_torque(self, q, theta=None) -> np.ndarray:
        """G(q; theta), (n,): the torques that hold the arm still (theta: the file's by default).

        Y(q, 0, 0, 0) theta (MODELS.md section 7), the gravity compensation a law applies.

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).
        theta : array_like, optional
            (p,) inertial parameters in :meth:`theta`'s order; default: the file's own.

        Returns
        -------
        numpy.ndarray
            (n,) joint torques, N m (N for a slide).

        Raises
        ------
        ValueError
            ``q`` does not have n entries.
        """
        self._at(q)
        theta = self.theta() if theta is None else np.asarray(theta, dtype=float)
        xaxis, xanchor, xpos, xmat = self._kernel_inputs()
        out = [0.0] * self.n
        chain.motion_axes(self._params, 0, self._work, 0, xaxis, xanchor)
        chain.gravity(self._params, 0, self._work, 0, xpos, xmat, theta.tolist(), 0, 0, out)
        return np.asarray(out)

    # -- the tip ------------------------------------------------------------------------------
    def tip_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """The tip site's position (m) and orientation (unit quaternion w, x, y, z) in the file's frame.

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).

        Returns
        -------
        position : numpy.ndarray
            (3,) the site ``tip``, m.
        quaternion : numpy.ndarray
            (4,) its orientation, w, x, y, z (MuJoCo's mju_mat2Quat of the site's rotation).

        Raises
        ------
        ValueError
            ``q`` does not have n entries.
        """
        self._at(q)
        site = self.structure.tip_site
        quaternion = np.zeros(4)
        mujoco.mju_mat2Quat(quaternion, self.data.site_xmat[site])
        return self.data.site_xpos[site].copy(), quaternion

    def tip_jacobian(self, q) -> np.ndarray:
        """(6, n): d(tip position)/dq, then the angular rows (rad/s per joint speed), world axes.

        MuJoCo's mj_jacSite of the site ``tip``; a joint off the path to the tip (a jaw) has a zero
        column.

        Parameters
        ----------
        q : array_like
            (n,) joint positions, rad (m for a slide joint).

        Returns
        -------
        numpy.ndarray
            (6, n): three linear rows (m/s per rad/s, or per m/s for a slide), then three angular
            rows.

        Raises
        ------
        ValueError
            ``q`` does not have n entries.
        """
        self._at(q)
        jacp, jacr = np.zeros((3, self.model.nv)), np.zeros((3, self.model.nv))
        mujoco.mj_jacSite(self.model, self.data, jacp, jacr, self.structure.tip_site)
        dofs = list(self.structure.dofs)
        return np.vstack([jacp[:, dofs], jacr[:, dofs]])

    def rcm(self) -> np.ndarray | None:
        """The remote centre of motion (site ``rcm``) in the file's frame, or None.

        Taken with every joint at 0 clipped into its range (a remote centre does not move).

        Returns
        -------
        numpy.ndarray or None
            (3,) the site ``rcm``, m; None when the arm has no such site.
        """
        if self.structure.rcm_site < 0:
            return None
        self._at(np.clip(np.zeros(self.n), self.joint_ranges[:, 0], self.joint_ranges[:, 1]))
        return self.data.site_xpos[self.structure.rcm_site].copy()

    def __repr__(self) -> str:
        return f"Arm({self.name!r}, n={self.n}, p={self.structure.p}, file={str(self.path)!r})"
