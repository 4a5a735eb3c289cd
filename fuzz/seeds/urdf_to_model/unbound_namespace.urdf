<robot name="r" xmlns:xmlns="http://x"><link name="a"/></robot>
