#!/usr/bin/python3
"""The DGHMM network of generator/vae.cpp in PyTorch (Debian's python3-torch), timed the same way
as bench/bench_model.cpp: forward + backward + Adam step on batches of 256 clips of 240 × 66,
first batch untimed. Run with /usr/bin/python3; bench_model calls it and prints the ratio.

It also shows how to load a natlab model file's weights in Python:
    python3 scripts/bench_model_pytorch.py --load models/default.pt
"""
import argparse
import json
import time

import torch
from torch import nn


class Vae(nn.Module):
    def __init__(self, window=240, dims=66, latent=100, channels=(32, 48, 64), final_channels=32,
                 final_kernel=25, input_noise=0.1):
        super().__init__()
        c = channels
        self.t8, self.c3, self.noise = window // 8, c[2], input_noise
        down = lambda i, o: nn.Conv1d(i, o, 4, stride=2, padding=1)
        up = lambda i, o: nn.ConvTranspose1d(i, o, 4, stride=2, padding=1)
        self.enc1, self.enc_bn1 = down(dims, c[0]), nn.BatchNorm1d(c[0])
        self.enc2, self.enc_bn2 = down(c[0], c[1]), nn.BatchNorm1d(c[1])
        self.enc3, self.enc_bn3 = down(c[1], c[2]), nn.BatchNorm1d(c[2])
        self.mu = nn.Linear(self.t8 * c[2], latent)
        self.logvar = nn.Linear(self.t8 * c[2], latent)
        self.dec_fc, self.dec_bn0 = nn.Linear(latent, self.t8 * c[2]), nn.BatchNorm1d(c[2])
        self.dec1, self.dec_bn1 = up(c[2], c[1]), nn.BatchNorm1d(c[1])
        self.dec2, self.dec_bn2 = up(c[1], c[0]), nn.BatchNorm1d(c[0])
        self.dec3, self.dec_bn3 = up(c[0], final_channels), nn.BatchNorm1d(final_channels)
        self.out = nn.Conv1d(final_channels, dims, final_kernel, padding=final_kernel // 2)

    def encode(self, x):  # x: N × T × D
        h = x.transpose(1, 2)
        h = torch.relu(self.enc_bn1(self.enc1(h)))
        h = torch.relu(self.enc_bn2(self.enc2(h)))
        h = torch.relu(self.enc_bn3(self.enc3(h)))
        h = h.flatten(1)
        return self.mu(h), self.logvar(h)

    def decode(self, z):
        h = torch.relu(self.dec_bn0(self.dec_fc(z).view(z.shape[0], self.c3, self.t8)))
        h = torch.relu(self.dec_bn1(self.dec1(h)))
        h = torch.relu(self.dec_bn2(self.dec2(h)))
        h = torch.relu(self.dec_bn3(self.dec3(h)))
        return self.out(h).transpose(1, 2)

    def forward(self, x):
        mu, logvar = self.encode(x + self.noise * torch.randn_like(x))
        z = mu + torch.exp(0.5 * logvar) * torch.randn_like(mu)
        return self.decode(z), mu, logvar


def load_natlab_model(path):
    """Returns (Vae with the file's weights, meta dict). A natlab model file is a TorchScript
    archive written by torch::serialize::OutputArchive: the JSON metadata is the attribute
    `meta`, the weights are the parameters and buffers of the submodule `model`."""
    archive = torch.jit.load(path, map_location="cpu")
    meta = json.loads(archive.meta)
    c = meta["config"]
    net = Vae(c["window"], c["dims"], c["latent"], tuple(c["channels"]), c["final_channels"],
              c["final_kernel"], c["input_noise"])
    state = {k: v for k, v in archive.model.state_dict().items()}
    net.load_state_dict(state, strict=False)
    missing = set(net.state_dict()) - set(state)
    assert not {k for k in missing if not k.endswith("num_batches_tracked")}, missing
    return net.eval(), meta


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--batches", type=int, default=4)
    ap.add_argument("--threads", type=int, default=0)
    ap.add_argument("--load", help="load a natlab model file and print a sample's shape")
    a = ap.parse_args()
    torch.set_num_threads(a.threads or torch.get_num_threads() or 1)
    if a.load:
        net, meta = load_natlab_model(a.load)
        with torch.no_grad():
            x = net.decode(torch.randn(2, meta["config"]["latent"]))
        std, mean = torch.tensor(meta["std"]), torch.tensor(meta["mean"])
        print("loaded", a.load, "epoch", meta["info"].get("epoch"), "sample", tuple((x * std + mean).shape))
        return
    torch.manual_seed(1)
    net = Vae()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    x_all = torch.randn(256 * (a.batches + 1), 240, 66)
    timed = 0.0
    for b in range(a.batches + 1):
        x = x_all[b * 256:(b + 1) * 256]
        t0 = time.perf_counter()
        recon, mu, logvar = net(x)
        rec = (recon - x).pow(2).sum() / x.shape[0]
        kl = (-0.5 * (1 + logvar - mu.pow(2) - logvar.exp())).sum() / x.shape[0]
        loss = rec + 0.5 * kl
        opt.zero_grad()
        loss.backward()
        opt.step()
        if b > 0:
            timed += time.perf_counter() - t0
    rate = 256 * a.batches / timed
    print(f"training (PyTorch {torch.__version__}, {torch.get_num_threads()} threads): {rate:.1f} clips/s  "
          f"({timed / a.batches:.2f} s per batch of 256, {a.batches} batches timed)")


if __name__ == "__main__":
    main()
