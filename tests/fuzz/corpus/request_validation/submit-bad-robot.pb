

alpha/../xGIF89a