# Flat rigid ground at z = -0.4904 m (paper-data M4: tires just touching at the Table 4 poses).
road: {z0: -0.4904}
