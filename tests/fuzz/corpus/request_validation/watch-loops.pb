
alpha