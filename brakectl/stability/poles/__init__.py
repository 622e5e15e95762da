"""Poles and modes at given speeds: modes, the coupled model's modal table, pole maps and
their least-stable subspace, root loci, and the MAC between mode sets."""
