R=$(dirname "$0")/../run_auto.sh
for B in 14 15 16 17 18; do $R ab $B > ab_$B.txt 2>&1; done
for N in 50 100 200 400; do
  $R brusselator $N 0.05 > bru_${N}_j1_0.05.txt 2>&1
  $R brusselator $N 0.5  > bru_${N}_j1_0.5.txt 2>&1
done
for N in 50 100 200; do
  $R brusselator $N 0.05 --jac 0 > bru_${N}_j0_0.05.txt 2>&1
  $R brusselator $N 0.5 --jac 0 > bru_${N}_j0_0.5.txt 2>&1
done
$R brusselator 400 0.5 --jac 0 > bru_400_j0_0.5.txt 2>&1
$R brusselator 50 0.05 --raw-norm > bru_50_j1_0.05_raw.txt 2>&1
$R brusselator 100 0.05 --raw-norm > bru_100_j1_0.05_raw.txt 2>&1
echo done > DONE
