def check(*a, **k): raise NotImplementedError
def sweep(*a, **k): raise NotImplementedError
def compare(*a, **k): raise NotImplementedError
