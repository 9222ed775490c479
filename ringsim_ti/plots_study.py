def plot_study(*a): pass
