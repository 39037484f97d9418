"""The force/torque pieces printed in Sec. 4.1-4.3 of the paper (A_t, b_t, v^i, c_t, w_t), as claims.

R = [[A, b], [b^T, c]] and the shape columns of V are (v~^i, torque part).
"""

import numpy as np


def rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


E1, E2 = np.array([1.0, 0.0]), np.array([0.0, 1.0])


def stretching(s, cl, cp):
    sig, gp, gm = s
    J = np.diag([cl, cp])
    Rs, Ri = rot(sig), rot(-sig)
    A = gp * Rs @ J @ Rs.T + gm * Ri @ J @ Ri.T
    b = cp / 2 * (gp**2 * Rs + gm**2 * Ri) @ E2
    v1 = cp / 2 * (gp**2 * Rs - gm**2 * Ri) @ E2
    v2p = cl / 2 * gp * Rs @ E1
    v2m = cl / 2 * gm * Ri @ E1
    c = cp / 3 * (gp**3 + gm**3)
    v3 = cp / 3 * (gp**3 - gm**3)
    R = np.block([[A, b[:, None]], [b[None, :], np.array([[c]])]])
    V = np.column_stack([np.r_[v1, v3], np.r_[v2p, 0.0], np.r_[v2m, 0.0]])
    return R, V


def sliding(s, cl, cp, L=1.0):
    sig, a = s
    J = np.diag([cl, cp])
    Rs, Ri = rot(sig), rot(-sig)
    A = a * Rs @ J @ Rs.T + (L + a) * Ri @ J @ Ri.T
    b = cp / 2 * ((L + a) ** 2 * Ri - a**2 * Rs) @ E2
    v1 = -cp / 2 * (a**2 * Rs + (L + a) ** 2 * Ri) @ E2
    v2 = cl * ((L + a) * Ri - a * Rs) @ E1
    c = cp / 3 * (a**3 + (L + a) ** 3)
    w = cp / 3 * (a**3 - (L + a) ** 3)
    R = np.block([[A, b[:, None]], [b[None, :], np.array([[c]])]])
    V = np.column_stack([np.r_[v1, w], np.r_[v2, 0.0]])
    return R, V


def growing(s, cl, cp):
    sig, bp, bm = s
    J = np.diag([cl, cp])
    Rs, Ri = rot(sig), rot(-sig)
    A = bp * Rs @ J @ Rs.T + bm * Ri @ J @ Ri.T
    b = cp / 2 * (bm**2 * Ri - bp**2 * Rs) @ E2
    v1 = -cp / 2 * (bp**2 * Rs + bm**2 * Ri) @ E2
    c = cp / 3 * (bp**3 + bm**3)
    w = cp / 3 * (bp**3 - bm**3)
    R = np.block([[A, b[:, None]], [b[None, :], np.array([[c]])]])
    V = np.column_stack([np.r_[v1, w], np.zeros(3), np.zeros(3)])
    return R, V


def telescopic_geometry(s, cl, cp, L=1.0):
    """Hand derivation from the telescopic geometry (outer [0, L], inner [a, 0] at L + eta - a)."""
    sig, ap, am = s
    J = np.diag([cl, cp])
    Rs, Ri = rot(sig), rot(-sig)
    Kp, Km = Rs @ J @ Rs.T, Ri @ J @ Ri.T
    A = (L - ap) * Kp + (L - am) * Km  # outer L plus exposed inner -a, same direction
    b = cp / 2 * ((L - ap) ** 2 * Rs + (L - am) ** 2 * Ri) @ E2
    c = cp / 3 * ((L - ap) ** 3 + (L - am) ** 3)
    v1 = cp / 2 * ((L - ap) ** 2 * Rs - (L - am) ** 2 * Ri) @ E2
    w = cp / 3 * ((L - ap) ** 3 - (L - am) ** 3)
    v2 = cl * ap * Rs @ E1  # inner material moves at -a_dot e+ over a length -a
    v3 = cl * am * Ri @ E1
    R = np.block([[A, b[:, None]], [b[None, :], np.array([[c]])]])
    V = np.column_stack([np.r_[v1, w], np.r_[v2, 0.0], np.r_[v3, 0.0]])
    return R, V
